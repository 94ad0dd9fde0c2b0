#include "io/dataset_reader.h"

#include <filesystem>
#include <stdexcept>

#include "core/error.h"
#include "io/internal/files.h"
#include "io/native_dataset.h"
#include "io/nyu_sscnet.h"
#include "io/scannet.h"
#include "io/seven_scenes.h"
#include "io/tum.h"

namespace semfuse::io {

namespace fs = std::filesystem;

namespace {

struct FormatEntry {
  DatasetFormat format;
  const char* name;
};
constexpr FormatEntry kFormats[] = {{DatasetFormat::kAuto, "auto"},
                                    {DatasetFormat::kNative, "native"},
                                    {DatasetFormat::kSevenScenes, "7scenes"},
                                    {DatasetFormat::kTum, "tum"},
                                    {DatasetFormat::kScanNet, "scannet"},
                                    {DatasetFormat::kNyuSscnet, "nyu"}};

bool isSensFile(const fs::path& path) {
  return internal::isFile(path) && path.extension() == ".sens";
}

}  // namespace

DatasetFormat parseDatasetFormat(const std::string& name) {
  std::string names;
  for (const FormatEntry& f : kFormats) {
    if (name == f.name) return f.format;
    names += (names.empty() ? "" : ", ") + std::string(f.name);
  }
  throw std::invalid_argument("unknown dataset format '" + name + "' (expected one of: " + names +
                              ")");
}

std::string formatName(DatasetFormat format) {
  for (const FormatEntry& f : kFormats)
    if (f.format == format) return f.name;
  return "unknown";
}

DatasetFormat detectDatasetFormat(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (!fs::exists(p, ec)) throw core::IoError(path, "no such file or directory");
  if (isSensFile(p)) return DatasetFormat::kScanNet;
  if (!internal::isDirectory(p))
    throw core::IoError(path, "not a dataset directory or a ScanNet .sens file");
  if (internal::isFile(p / "dataset.json")) return DatasetFormat::kNative;
  if (internal::hasNumberedFile(p, "frame-", ".depth.png") ||
      internal::hasNumberedFile(p / "rgbd-frames", "frame-", ".depth.png"))
    return DatasetFormat::kSevenScenes;
  if (internal::isFile(p / "depth.txt") && internal::isFile(p / "groundtruth.txt"))
    return DatasetFormat::kTum;
  if (internal::isDirectory(p / "intrinsic") && internal::isDirectory(p / "depth"))
    return DatasetFormat::kScanNet;
  if (isNyuSscnet(path)) return DatasetFormat::kNyuSscnet;
  throw core::IoError(path,
                      "unrecognised dataset layout: expected dataset.json (native), "
                      "frame-XXXXXX.depth.png here or in rgbd-frames/ (7-Scenes), depth.txt and "
                      "groundtruth.txt (TUM), intrinsic/ and depth/ (ScanNet export), a .sens "
                      "file (ScanNet) or depth.png, labels13.png and gt_volume.npz (NYU + SSCNet)");
}

core::Dataset openDataset(const std::string& path, DatasetFormat format) {
  if (format == DatasetFormat::kAuto) format = detectDatasetFormat(path);
  switch (format) {
    case DatasetFormat::kNative:
      return readNativeDataset(path);
    case DatasetFormat::kSevenScenes:
      return readSevenScenes(path);
    case DatasetFormat::kTum:
      return readTum(path);
    case DatasetFormat::kScanNet:
      return internal::isFile(path) ? readScanNetSens(path) : readScanNetExport(path);
    case DatasetFormat::kNyuSscnet:
      return readNyuSscnet(path);
    case DatasetFormat::kAuto:
      break;
  }
  throw std::invalid_argument("openDataset: invalid dataset format");
}

}  // namespace semfuse::io
