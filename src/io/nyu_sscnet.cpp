#include "io/nyu_sscnet.h"

#include "core/error.h"
#include "core/palette.h"
#include "io/image_io.h"
#include "io/internal/files.h"
#include "io/internal/reader_util.h"
#include "io/internal/text.h"
#include "io/npz.h"

#include <filesystem>

namespace semfuse::io {

namespace fs = std::filesystem;

constexpr double kMillimetres = 1000;  // depth.png units per metre

bool isNyuSscnet(const std::string& dir) {
  const fs::path p(dir);
  return internal::isFile(p / "depth.png") && internal::isFile(p / "labels13.png") &&
         internal::isFile(p / "gt_volume.npz");
}

namespace {

core::LabelVolume readGroundTruth(const std::string& path, const core::LabelSet& labels) {
  const auto arrays = readNpz(path, {"labels", "origin_m", "voxel_size_m"});  // (the names are strings)
  auto get = [&](const char* key) -> const NpyArray& {
    const auto it = arrays.find(key);
    if (it == arrays.end()) throw core::IoError(path, std::string("no array '") + key + "'");
    return it->second;
  };
  try {
    const std::vector<double> origin = get("origin_m").as<double>();
    const std::vector<double> voxel = get("voxel_size_m").as<double>();
    const NpyArray& l = get("labels");
    if (origin.size() != 3 || voxel.size() != 1 || l.shape.size() != 3)
      throw core::IoError(path, "expected origin_m (3), voxel_size_m (1) and labels [z, y, x]");
    core::Grid grid;
    grid.origin_m = {origin[0], origin[1], origin[2]};
    grid.voxel_size_m = voxel[0];
    grid.dims = {static_cast<int>(l.shape[2]), static_cast<int>(l.shape[1]), static_cast<int>(l.shape[0])};
    core::LabelVolume gt(grid);
    const std::vector<uint8_t> ids = l.as<uint8_t>();
    const int free_label = labels.freeLabel();
    for (size_t v = 0; v < ids.size(); ++v) {
      const uint8_t id = ids[v];
      if (id == 0) gt.labels[v] = static_cast<uint8_t>(free_label);
      else if (id <= free_label) gt.labels[v] = static_cast<uint8_t>(id - 1);
      else if (id == 255) gt.labels[v] = core::kUnknownLabel;
      else throw core::IoError(path, "label " + std::to_string(id) + " is not an SSCNet-11 id (0–11, 255)");
    }
    return gt;
  } catch (const std::invalid_argument& e) {
    throw core::IoError(path, e.what());
  }
}

}  // namespace

core::Dataset readNyuSscnet(const std::string& dir) {
  internal::requireDirectory(dir);
  const fs::path root(dir);
  core::Dataset ds;
  ds.root = dir;
  ds.name = root.filename().string();
  ds.labels.classes = core::sscnetClasses();
  ds.ground_truth = readGroundTruth((root / "gt_volume.npz").string(), ds.labels);

  const std::string depth_path = (root / "depth.png").string();
  const core::DepthImage depth = readDepthPng(depth_path, kMillimetres);
  core::SensorInfo info;
  info.name = "kinect";
  info.model = "real-kinect";
  const std::string k_path = (root / "camera-intrinsics.txt").string();
  info.intrinsics = internal::intrinsicsFromK(internal::readMatrix(k_path, 3, 3), depth.width(), depth.height(), k_path);
  info.intrinsics.validate(k_path);
  const core::RigidTransform pose = internal::readPoseFile((root / "pose.txt").string());
  const std::string labels_path = (root / "labels13.png").string();
  const int width = depth.width(), height = depth.height();
  core::SensorStream::SimpleLoader load = [depth_path, labels_path, pose, width, height](size_t) {
    core::Frame f;
    f.T_world_camera = pose;
    f.depth_m = readDepthPng(depth_path, kMillimetres, width, height);
    const core::GrayImage l13 = readGrayImage(labels_path, width, height);
    f.labels = core::LabelImage(width, height, 1, core::kNoLabel);
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const uint8_t id = l13(u, v);
        if (id >= kNyu13ToSscnet11.size())
          throw core::IoError(labels_path, "label " + std::to_string(id) + " is not a 13-class NYU id (0–13)");
        const uint8_t s = kNyu13ToSscnet11[id];
        if (s != 255) f.labels(u, v) = static_cast<uint16_t>(s - 1);
      }
    return f;
  };
  ds.sensors.emplace_back(info, std::vector<double>{0.0}, std::vector<core::RigidTransform>{pose}, load);
  return ds;
}

}  // namespace semfuse::io
