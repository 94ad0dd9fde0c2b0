// Fuses a synthetic view of a wall with semfuse::fusion, meshes it with semfuse::mesh, round-trips
// its depth through a float TIFF (OpenCV's image codecs, which semfuse::io loads on first use from
// the plugin installed beside it) and loads a checkpoint with semfuse::nn — without seeing
// LibTorch or OpenCV.
#include "fusion/multi_sensor_fuser.h"
#include "io/image_io.h"
#include "mesh/marching_cubes.h"
#include "nn/reconstruction_model.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

int main(int argc, char** argv) {
  using namespace semfuse;
  core::Grid grid = core::Grid::fromBounds({-1, -1, 0}, {1, 1, 2}, 0.05);
  fusion::MultiSensorFuser fuser(grid, 2, {"camera"});
  core::PinholeIntrinsics K{100, 100, 31.5, 23.5, 64, 48};
  core::Frame frame;
  frame.depth_m = core::DepthImage(64, 48, 1, 1.5f);  // a wall 1.5 m in front of the camera
  fuser.integrate(0, frame, K);
  const core::TsdfVolume tsdf = fuser.fusedTsdf();
  std::vector<uint8_t> valid(tsdf.weight.size());
  for (size_t v = 0; v < valid.size(); ++v) valid[v] = tsdf.weight[v] > 0;
  const core::TriangleMesh wall = mesh::marchingCubes(tsdf.tsdf, grid, 0.f, &valid);
  std::printf("triangles %zu\n", wall.triangles.size());
  if (wall.triangles.empty()) return 1;
  const std::string tiff =
      (std::filesystem::temp_directory_path() / ("semfuse_consumer_" + std::to_string(getpid()) + ".tiff")).string();
  io::writeDepthFloat(tiff, frame.depth_m);
  const core::DepthImage back = io::readDepthFloat(tiff, 64, 48);
  std::filesystem::remove(tiff);
  if (back.storage() != frame.depth_m.storage()) return 1;
  std::printf("depth through TIFF: same\n");
  if (argc > 1) {
    const nn::ReconstructionModel model = nn::ReconstructionModel::load(argv[1]);
    std::printf("model parameters %lld\n", static_cast<long long>(model.numParameters()));
  }
  return 0;
}
