// TSDF integration throughput: semfuse vs Open3D's ScalableTSDFVolume, same frames, same voxel
// size and truncation, measured in the same run. Frames are decoded before timing, so only
// integration is measured. semfuse rows: the plain TSDF on a dense grid (the box the sparse
// fusion found), and what `semfuse fuse` does — semantic data term + TSDF into voxel blocks,
// unbounded — and the features on the dense grid. Usage:
//   bench_tsdf_integration [DATASET=../shared/data/7scenes-50] [--repeats N] [--voxel-sizes 0.02,0.01]
#include "core/timer.h"
#include "core/tsdf_volume.h"
#include "core/feature_volume.h"
#include "fusion/feature_extractor.h"
#include "fusion/multi_sensor_fuser.h"
#include "fusion/semantic_tsdf_integrator.h"
#include "io/dataset_reader.h"

#include <open3d/Open3D.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

using namespace semfuse;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}


}  // namespace

int main(int argc, char** argv) {
  std::string dataset_path = "../shared/data/7scenes-50";
  int repeats = 5;
  std::vector<double> voxel_sizes = {0.02, 0.01};
  const double max_depth_m = 4.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--voxel-sizes" && i + 1 < argc) {
      voxel_sizes.clear();
      std::stringstream ss(argv[++i]);
      std::string item;
      while (std::getline(ss, item, ',')) voxel_sizes.push_back(std::stod(item));
    } else {
      dataset_path = a;
    }
  }
  try {
    const core::Dataset ds = io::openDataset(dataset_path);
    const core::SensorStream& stream = ds.sensors.at(0);
    const core::PinholeIntrinsics& K = stream.info().intrinsics;
    std::vector<core::Frame> frames;
    std::vector<open3d::geometry::RGBDImage> o3d_frames;
    for (size_t i = 0; i < stream.size(); ++i) {
      frames.push_back(stream.load(i));
      const core::Frame& f = frames.back();
      open3d::geometry::Image depth, color;
      depth.Prepare(K.width, K.height, 1, 4);
      float* d = depth.PointerAs<float>();
      for (size_t p = 0; p < f.depth_m.size(); ++p)  // Open3D's depth_trunc, applied up front
        d[p] = f.depth_m.data()[p] <= max_depth_m ? f.depth_m.data()[p] : 0.f;
      color.Prepare(K.width, K.height, 1, 4);  // intensity unused with NoColor
      auto rgbd = open3d::geometry::RGBDImage(color, depth);
      o3d_frames.push_back(rgbd);
    }
    const open3d::camera::PinholeCameraIntrinsic o3d_K(K.width, K.height, K.fx, K.fy, K.cx, K.cy);
    std::printf("TSDF integration of %zu frames (%dx%d) from %s, %d threads, median of %d runs\n",
                frames.size(), K.width, K.height, dataset_path.c_str(), omp_get_max_threads(),
                repeats);
    std::printf("%-8s %-16s %10s %10s %12s\n", "voxel", "method", "seconds", "frames/s", "voxels");
    for (double vs : voxel_sizes) {
      fusion::IntegratorOptions opt;
      opt.band_voxels = 2.0;
      opt.max_depth_m = max_depth_m;
      // Dense volumes do not carve free space into the TSDF; the blocks (as `fuse`) do.
      fusion::IntegratorOptions dense_opt = opt;
      dense_opt.carve_free_space = false;
      const fusion::SemanticTsdfIntegrator integrator(dense_opt);
      // Sparse fusion as `semfuse fuse` runs it; its box is the dense rows' grid.
      std::vector<double> blocks_t;
      core::Grid grid;
      size_t num_blocks = 0;
      for (int r = 0; r < repeats; ++r) {
        fusion::MultiSensorFuser fuser(core::VoxelLattice{Eigen::Vector3d::Zero(), vs}, ds.labels.numLabels(),
                                       {stream.info().name}, opt);
        const core::Stopwatch t;
        for (size_t first = 0; first < frames.size(); first += fusion::MultiSensorFuser::kFrameBatch) {
          std::vector<const core::Frame*> batch;  // as integrateStream: a few frames at once
          for (size_t i = first; i < std::min(frames.size(), first + fusion::MultiSensorFuser::kFrameBatch); ++i)
            batch.push_back(&frames[i]);
          fuser.integrate(0, batch, K);
        }
        blocks_t.push_back(t.seconds());
        grid = fuser.grid();
        num_blocks = fuser.blocks(0).numBlocks();
      }
      const double trunc = integrator.bandMetres(vs);
      std::vector<double> ours, peer;
      for (int r = 0; r < repeats; ++r) {
        core::TsdfVolume vol(grid, static_cast<float>(trunc));  // allocation outside the timing
        const core::Stopwatch t0;
        for (const auto& f : frames) integrator.integrate(f, K, nullptr, &vol);
        ours.push_back(t0.seconds());

        open3d::pipelines::integration::ScalableTSDFVolume o3d(
            vs, trunc, open3d::pipelines::integration::TSDFVolumeColorType::NoColor);
        const core::Stopwatch t1;
        for (size_t i = 0; i < frames.size(); ++i)
          o3d.Integrate(o3d_frames[i], o3d_K, frames[i].T_world_camera.inverse().matrix());
        peer.push_back(t1.seconds());
      }
      // The rest of semfuse's fusion on the same frames, against the plain TSDF above.
      std::vector<double> semantic_t, feature_t;
      const fusion::FeatureExtractor extractor(opt);
      for (int r = 0; r < repeats; ++r) {
        core::SemanticVolume sem(grid, ds.labels.numLabels());
        core::TsdfVolume vol(grid, static_cast<float>(trunc));
        core::Stopwatch t0;
        for (const auto& f : frames) integrator.integrate(f, K, &sem, &vol);
        semantic_t.push_back(t0.seconds());
        core::FeatureVolume fv(grid);
        t0 = core::Stopwatch();
        for (const auto& f : frames) extractor.extract(f, K, 0, &fv);
        feature_t.push_back(t0.seconds());
      }
      const double a = median(ours), b = median(peer);
      std::printf("%-8.3f %-16s %10.3f %10.1f %12lld\n", vs, "semfuse", a, frames.size() / a,
                  static_cast<long long>(grid.numVoxels()));
      std::printf("%-8.3f %-16s %10.3f %10.1f %12s\n", vs, "open3d-scalable", b,
                  frames.size() / b, "-");
      std::printf("%-8.3f ratio semfuse/open3d throughput: %.2fx\n", vs, b / a);
      std::printf("%-8.3f %-16s %10.3f %10.1f   (%.2fx plain TSDF)\n", vs, "semantic+tsdf",
                  median(semantic_t), frames.size() / median(semantic_t), median(semantic_t) / a);
      std::printf("%-8.3f %-16s %10.3f %10.1f   (%.2fx plain TSDF, %.2fx open3d; %zu blocks = %.1f%% of the box)\n", vs,
                  "blocks, carving", median(blocks_t), frames.size() / median(blocks_t), median(blocks_t) / a,
                  b / median(blocks_t), num_blocks, 100.0 * num_blocks * core::kBlockVoxels / grid.numVoxels());
      std::printf("%-8.3f %-16s %10.3f %10.1f   (%.2fx plain TSDF)\n", vs, "features (d,g)",
                  median(feature_t), frames.size() / median(feature_t), median(feature_t) / a);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_tsdf_integration: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
