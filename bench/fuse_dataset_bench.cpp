// The C++ call the Python module's `fuse` wraps, timed the same way (bench/python_overhead.sh):
// open the dataset, fuse every frame (loading its own frames), then the uniform combination,
// input labels and fused TSDF. Prints each run's seconds and the median.
#include "core/timer.h"
#include "fusion/dataset_fusion.h"
#include "fusion/multi_sensor_fuser.h"
#include "io/dataset_reader.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace semfuse;
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_fuse_dataset DATASET [VOXEL_SIZE] [REPEATS]\n");
    return 2;
  }
  const std::string path = argv[1];
  fusion::DatasetFusionOptions options;
  options.voxel_size_m = argc > 2 ? std::atof(argv[2]) : 0.02;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  std::vector<double> seconds;
  for (int r = 0; r < repeats; ++r) {
    const core::Stopwatch watch;
    const core::Dataset ds = io::openDataset(path);
    const fusion::DatasetFusion run = fusion::fuseDataset(ds, options);
    const std::vector<float> data_term = run.fuser->standardDataTerm();
    const core::LabelVolume labels = run.fuser->inputLabels(data_term);
    const core::TsdfVolume tsdf = run.fuser->fusedTsdf();
    const std::vector<uint8_t> observed = run.fuser->observed();
    seconds.push_back(watch.seconds());
    std::printf("c++ run %d: %.3f s (%zu voxels observed of %lld)\n", r, seconds.back(),
                size_t(std::count(observed.begin(), observed.end(), 1)), static_cast<long long>(tsdf.grid.numVoxels()));
  }
  std::sort(seconds.begin(), seconds.end());
  std::printf("c++ median: %.3f s\n", seconds[seconds.size() / 2]);
  return 0;
}
