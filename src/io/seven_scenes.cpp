#include "io/seven_scenes.h"

#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "io/image_io.h"
#include "io/internal/files.h"
#include "io/internal/reader_util.h"
#include "io/internal/text.h"

namespace semfuse::io {

namespace fs = std::filesystem;

namespace {

constexpr double kDepthScale = 1000;  // 16-bit millimetres
constexpr double kFrameRateHz = 30;   // Kinect v1; 7-Scenes stores no timestamps
const char* const kPrefix = "frame-";
const char* const kDepthSuffix = ".depth.png";

}  // namespace

core::Dataset readSevenScenes(const std::string& dir) {
  internal::requireDirectory(dir);
  const fs::path root(dir);
  fs::path frames_dir = root;
  if (!internal::hasNumberedFile(root, kPrefix, kDepthSuffix)) {
    if (!internal::hasNumberedFile(root / "rgbd-frames", kPrefix, kDepthSuffix))
      throw core::IoError(dir, "no frames found in " + dir +
                                   " (expected frame-XXXXXX.depth.png here or in rgbd-frames/)");
    frames_dir = root / "rgbd-frames";
  }
  const std::vector<internal::NumberedFile> depth_files =
      internal::listNumberedFiles(frames_dir, kPrefix, kDepthSuffix);

  // The image size comes from the data rather than the 640×480 of the original release, so that
  // a resized copy with a matching camera-intrinsics.txt also loads.
  const core::DepthImage first = readDepthPng(depth_files.front().path.string(), kDepthScale);
  core::PinholeIntrinsics intrinsics{585, 585, 320, 240, first.width(), first.height()};
  std::string intrinsics_source = dir + " (default 7-Scenes intrinsics)";
  for (const fs::path& candidate :
       {root / "camera-intrinsics.txt", frames_dir / "camera-intrinsics.txt"}) {
    if (!internal::isFile(candidate)) continue;
    intrinsics_source = candidate.string();
    intrinsics = internal::intrinsicsFromK(internal::readMatrix(intrinsics_source, 3, 3),
                                           first.width(), first.height(), intrinsics_source);
    break;
  }
  if (intrinsics_source.rfind(dir + " (default", 0) == 0) {  // assumed, not read: say so
    const std::string size = std::to_string(first.width()) + "x" + std::to_string(first.height());
    std::fprintf(stderr,
                 "note: %s has no camera-intrinsics.txt; assuming the 7-Scenes Kinect intrinsics "
                 "fx = fy = 585, cx = 320, cy = 240%s\n",
                 dir.c_str(), size == "640x480" ? "" : (" (of 640x480 images; these are " + size + ")").c_str());
  }
  intrinsics.validate(intrinsics_source);

  std::vector<internal::RgbdFrameFiles> files;
  std::vector<double> timestamps;
  std::vector<core::RigidTransform> poses;
  for (const internal::NumberedFile& df : depth_files) {
    const std::string name = df.path.filename().string();
    const std::string stem = name.substr(0, name.size() - std::string(kDepthSuffix).size());
    poses.push_back(internal::readPoseFile((frames_dir / (stem + ".pose.txt")).string()));
    timestamps.push_back(static_cast<double>(df.number) / kFrameRateHz);
    files.push_back({df.path.string(),
                     internal::firstExistingFile(frames_dir, stem, {".color.png", ".color.jpg"})});
  }

  return internal::makeRealDataset(
      internal::baseName(root), dir,
      internal::makeRgbdFileStream("kinect", intrinsics, kFrameRateHz, kDepthScale,
                                   std::move(timestamps), std::move(poses), std::move(files)));
}

}  // namespace semfuse::io
