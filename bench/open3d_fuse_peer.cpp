// The whole-process peer of `semfuse fuse`: Open3D 0.16 reads a native semfuse dataset's depth
// frames itself (PNG, its own decoder), integrates them into a ScalableTSDFVolume and writes the
// extracted mesh — what a user of Open3D runs to get a surface from the same frames. Usage:
//   bench_open3d_fuse_peer SCENE_DIR SENSOR VOXEL_M OUT.ply
// Truncation 2 voxels (semfuse's band), no depth cut-off (semfuse's default). Prints seconds.
#include <nlohmann/json.hpp>
#include <open3d/Open3D.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: bench_open3d_fuse_peer SCENE_DIR SENSOR VOXEL_M OUT.ply\n");
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  const std::string dir = argv[1], sensor = argv[2], out = argv[4];
  const double voxel = std::atof(argv[3]);
  std::ifstream meta_file(dir + "/dataset.json");
  const nlohmann::json meta = nlohmann::json::parse(meta_file);
  nlohmann::json info;
  for (const auto& s : meta.at("sensors"))
    if (s.at("name") == sensor) info = s;
  if (info.is_null()) {
    std::fprintf(stderr, "%s/dataset.json: no sensor '%s'\n", dir.c_str(), sensor.c_str());
    return 1;
  }
  const std::string folder = dir + "/" + info.at("folder").get<std::string>();
  const open3d::camera::PinholeCameraIntrinsic K(info.at("width"), info.at("height"), info.at("fx"), info.at("fy"),
                                                 info.at("cx"), info.at("cy"));
  const double depth_scale = info.at("depth_scale");
  open3d::pipelines::integration::ScalableTSDFVolume volume(voxel, 2 * voxel,
                                                            open3d::pipelines::integration::TSDFVolumeColorType::NoColor);
  std::ifstream trajectory(folder + "/trajectory.txt");
  std::string line;
  int frame = 0;
  open3d::geometry::Image color;
  color.Prepare(info.at("width"), info.at("height"), 1, 4);
  while (std::getline(trajectory, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double stamp;
    Eigen::Matrix4d T_world_camera;
    ss >> stamp;
    for (int i = 0; i < 16; ++i) ss >> T_world_camera(i / 4, i % 4);
    char name[32];
    std::snprintf(name, sizeof name, "/depth/%06d.png", frame++);
    open3d::geometry::Image depth;
    if (!open3d::io::ReadImage(folder + name, depth)) {
      std::fprintf(stderr, "cannot read %s%s\n", folder.c_str(), name);
      return 1;
    }
    const auto depth_m = depth.ConvertDepthToFloatImage(depth_scale, 1e9);
    volume.Integrate(open3d::geometry::RGBDImage(color, *depth_m), K, T_world_camera.inverse());
  }
  const auto mesh = volume.ExtractTriangleMesh();
  if (!open3d::io::WriteTriangleMesh(out, *mesh)) return 1;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("open3d: %d frames, %zu triangles, %.3f s\n", frame, mesh->triangles_.size(), seconds);
  return 0;
}
