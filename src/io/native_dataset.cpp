#include "io/native_dataset.h"

#include "core/label_ceiling.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <exception>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "io/internal/cv_image.h"
#include "io/internal/files.h"
#include "io/internal/text.h"
#include "io/npz.h"

namespace semfuse::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormatName = "semfuse-native";
constexpr int kFormatVersion = 1;
constexpr const char* kDatasetFile = "dataset.json";
constexpr const char* kTrajectoryFile = "trajectory.txt";
constexpr const char* kGroundTruthFile = "ground_truth.npz";
/// Labels are stored as uint8 with kUnknownLabel = 255, so at most 254 classes + free space.
constexpr size_t kMaxClasses = 254;

/// The optional per-frame images, each in its own sub-folder with the depth numbering.
enum class Channel { kIntensity, kColor, kLabels, kLabelProbs, kRight, kOutliers };
constexpr int kNumChannels = 6;
using ChannelFlags = std::array<bool, kNumChannels>;

const char* channelFolder(Channel c) {
  switch (c) {
    case Channel::kIntensity:
      return "intensity";
    case Channel::kColor:
      return "color";
    case Channel::kLabels:
      return "labels";
    case Channel::kLabelProbs:
      return "label_probs";
    case Channel::kRight:
      return "right";
    case Channel::kOutliers:
      return "outliers";
  }
  return "";
}
const char* channelExtension(Channel c) { return c == Channel::kLabelProbs ? ".npz" : ".png"; }

bool hasChannel(const core::Frame& f, Channel c) {
  switch (c) {
    case Channel::kIntensity:
      return !f.intensity.empty();
    case Channel::kColor:
      return !f.color.empty();
    case Channel::kLabels:
      return !f.labels.empty();
    case Channel::kLabelProbs:
      return !f.label_probs.empty();
    case Channel::kRight:
      return !f.right_intensity.empty();
    case Channel::kOutliers:
      return !f.outlier_mask.empty();
  }
  return false;
}

/// "000042": six digits sort by name in file browsers for sequences up to a million frames.
std::string frameFileName(size_t i, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06zu", i);
  return buf + std::string(ext);
}

// ---------------------------------------------------------------------------------------------
// dataset.json field access with errors naming the file and the field

class JsonFields {
 public:
  JsonFields(const json& obj, std::string path, std::string context)
      : obj_(obj), path_(std::move(path)), context_(std::move(context)) {
    if (!obj_.is_object()) fail("", "must be a JSON object");
  }

  bool has(const char* key) const { return obj_.contains(key) && !obj_.at(key).is_null(); }
  const json& get(const char* key) const {
    if (!has(key)) fail(key, "is missing");
    return obj_.at(key);
  }
  std::string string(const char* key) const {
    const json& v = get(key);
    if (!v.is_string()) fail(key, "must be a string");
    return v.get<std::string>();
  }
  double number(const char* key) const {
    const json& v = get(key);
    if (!v.is_number()) fail(key, "must be a number");
    return v.get<double>();
  }
  double finiteNumber(const char* key) const {
    const double v = number(key);
    if (!std::isfinite(v)) fail(key, "must be finite");
    return v;
  }
  double positiveNumber(const char* key) const {
    const double v = number(key);
    if (!(std::isfinite(v) && v > 0)) fail(key, "must be positive, got " + std::to_string(v));
    return v;
  }
  int positiveInt(const char* key) const {
    const json& v = get(key);
    if (!v.is_number_integer() || v.get<int64_t>() <= 0 ||
        v.get<int64_t>() > std::numeric_limits<int>::max())
      fail(key, "must be a positive integer");
    return static_cast<int>(v.get<int64_t>());
  }
  Eigen::Vector3d vector3(const char* key) const {
    const json& v = get(key);
    if (!v.is_array() || v.size() != 3) fail(key, "must be an array of 3 numbers");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        fail(key, "must be an array of 3 finite numbers");
      out[i] = v[i].get<double>();
    }
    return out;
  }
  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    std::string field = context_;
    if (!key.empty()) field += (field.empty() ? "" : ".") + key;
    throw core::IoError(
        path_, (field.empty() ? std::string("top level") : "\"" + field + "\"") + " " + why);
  }

 private:
  const json& obj_;
  std::string path_;
  std::string context_;
};

/// A sensor folder name must stay inside the dataset directory.
bool isSafeRelativeFolder(const std::string& folder) {
  if (folder.empty()) return false;
  const fs::path p(folder);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  for (const fs::path& part : p)
    if (part == "..") return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// Reading

struct SensorLayout {
  fs::path folder;
  double depth_scale = 5000;
  bool float_depth = false;  ///< depth_format "float32": depth/NNNNNN.tiff in metres
  int width = 0, height = 0;
  size_t num_classes = 0;  ///< K − 1: channels of label_probs, bound of pixel labels
  ChannelFlags present{};
};

std::string channelPath(const SensorLayout& s, Channel c, size_t i) {
  return (s.folder / channelFolder(c) / frameFileName(i, channelExtension(c))).string();
}

core::Image<float> readLabelProbs(const std::string& path, int width, int height, size_t channels) {
  const std::map<std::string, NpyArray> arrays = readNpz(path);
  const auto it = arrays.find("probs");
  if (it == arrays.end()) throw core::IoError(path, "missing array \"probs\"");
  const NpyArray& a = it->second;
  const std::vector<int64_t> expected{height, width, static_cast<int64_t>(channels)};
  if (a.dtype != "<f4" || a.shape != expected) {
    std::ostringstream s;
    s << "\"probs\" must be float32 (<f4) of shape (" << height << ", " << width << ", " << channels
      << "), got " << a.dtype << " of shape (";
    for (size_t i = 0; i < a.shape.size(); ++i) s << (i ? ", " : "") << a.shape[i];
    s << ")";
    throw core::IoError(path, s.str());
  }
  core::Image<float> probs(width, height, static_cast<int>(channels));
  probs.storage() = a.as<float>();
  for (float p : probs.storage())
    if (!std::isfinite(p)) throw core::IoError(path, "\"probs\" contains NaN or infinite values");
  return probs;
}

/// Calls fail(message) if a pixel label is neither a class index (0 … num_classes − 1) nor
/// kNoLabel: fusion indexes per-class arrays with it.
template <typename Fail>
void checkPixelLabels(const core::LabelImage& labels, size_t num_classes, Fail&& fail) {
  if (core::labelCeiling(labels) <= num_classes) return;  // then look for the bad pixel
  for (int v = 0; v < labels.height(); ++v)
    for (int u = 0; u < labels.width(); ++u) {
      const uint16_t l = labels(u, v);
      if (l != core::kNoLabel && l >= num_classes)
        fail("pixel (" + std::to_string(u) + ", " + std::to_string(v) + ") has label " +
             std::to_string(l) + ", but the dataset has " + std::to_string(num_classes) +
             " classes (labels 0.." + std::to_string(num_classes - 1) + ", 65535 = none)");
    }
}

core::Frame loadNativeFrame(const SensorLayout& s, size_t i, const core::FrameParts& parts) {
  core::Frame f;
  const int w = s.width, h = s.height;
  f.depth_m = s.float_depth
                  ? readDepthFloat((s.folder / "depth" / frameFileName(i, ".tiff")).string(), w, h)
                  : readDepthPng((s.folder / "depth" / frameFileName(i, ".png")).string(),
                                 s.depth_scale, w, h);
  auto present = [&](Channel c) { return s.present[static_cast<int>(c)]; };
  if (parts.images && present(Channel::kIntensity))
    f.intensity = readGrayImage(channelPath(s, Channel::kIntensity, i), w, h);
  if (parts.images && present(Channel::kColor)) f.color = readColorImage(channelPath(s, Channel::kColor, i), w, h);
  if (present(Channel::kLabels)) {
    const std::string path = channelPath(s, Channel::kLabels, i);
    f.labels = readLabelPng(path, w, h);
    checkPixelLabels(f.labels, s.num_classes,
                     [&](const std::string& why) { throw core::IoError(path, why); });
  }
  if (present(Channel::kLabelProbs))
    f.label_probs = readLabelProbs(channelPath(s, Channel::kLabelProbs, i), w, h, s.num_classes);
  if (parts.images && present(Channel::kRight))
    f.right_intensity = readGrayImage(channelPath(s, Channel::kRight, i), w, h);
  if (parts.outlier_mask && present(Channel::kOutliers))
    f.outlier_mask = readGrayImage(channelPath(s, Channel::kOutliers, i), w, h);
  return f;
}

/// trajectory.txt: "timestamp_s m00 m01 … m33" per frame, camera-to-world row-major.
void readTrajectory(const std::string& path, std::vector<double>* timestamps,
                    std::vector<core::RigidTransform>* poses) {
  for (const internal::TextRecord& r : internal::readRecords(path, /*skip_comments=*/true)) {
    const std::vector<double> v = internal::parseNumbers(
        r, 0, 17, path, "'timestamp_s' and the 16 numbers of a row-major 4x4 pose");
    if (!std::isfinite(v[0]))
      throw core::IoError(path, "line " + std::to_string(r.line) + ": timestamp is not finite");
    if (!timestamps->empty() && v[0] < timestamps->back())
      throw core::IoError(path, "line " + std::to_string(r.line) + ": timestamp " +
                                    internal::formatExact(v[0]) +
                                    " is earlier than the previous frame's");
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = v[1 + k];
    poses->push_back(core::RigidTransform::fromMatrix(m, path + " line " + std::to_string(r.line)));
    timestamps->push_back(v[0]);
  }
  if (poses->empty()) throw core::IoError(path, "no frames found in " + path);
}

/// The label volume of ground_truth.npz and, in *visible, its optional "visible" mask (uint8, the
/// labels' shape; left empty when absent).
core::LabelVolume readGroundTruth(const std::string& path, int num_labels, std::vector<uint8_t>* visible) {
  const std::map<std::string, NpyArray> arrays = readNpz(path);
  auto require = [&](const char* name, const char* dtype, size_t ndim) -> const NpyArray& {
    const auto it = arrays.find(name);
    if (it == arrays.end())
      throw core::IoError(path, "missing array \"" + std::string(name) + "\"");
    if (it->second.dtype != dtype || it->second.shape.size() != ndim)
      throw core::IoError(path, "array \"" + std::string(name) + "\" must be " + dtype + " with " +
                                    std::to_string(ndim) + " dimension(s), got " +
                                    it->second.dtype + " with " +
                                    std::to_string(it->second.shape.size()));
    return it->second;
  };
  const NpyArray& labels = require("labels", "<u1", 3);
  const NpyArray& origin = require("origin", "<f8", 1);
  const NpyArray& voxel_size = require("voxel_size", "<f8", 1);
  if (origin.shape[0] != 3) throw core::IoError(path, "\"origin\" must have 3 elements");
  if (voxel_size.shape[0] != 1) throw core::IoError(path, "\"voxel_size\" must have 1 element");
  for (int64_t n : labels.shape)
    if (n <= 0 || n > std::numeric_limits<int>::max())
      throw core::IoError(path, "\"labels\" has an empty or too large dimension");
  core::Grid grid;
  const std::vector<double> o = origin.as<double>();
  grid.origin_m = Eigen::Vector3d(o[0], o[1], o[2]);
  grid.voxel_size_m = voxel_size.as<double>()[0];
  // NumPy order is (nz, ny, nx) with x fastest, the same memory layout as core::Grid.
  grid.dims = Eigen::Vector3i(static_cast<int>(labels.shape[2]), static_cast<int>(labels.shape[1]),
                              static_cast<int>(labels.shape[0]));
  try {
    grid.validate(path);
  } catch (const std::invalid_argument& e) {
    throw core::IoError(path, e.what());
  }
  core::LabelVolume volume;
  volume.grid = grid;
  volume.labels = labels.as<uint8_t>();
  if (volume.labels.size() != static_cast<size_t>(grid.numVoxels()))
    throw core::IoError(path, "\"labels\" holds " + std::to_string(volume.labels.size()) +
                                  " values for a " + grid.describe() + " grid");
  for (size_t i = 0; i < volume.labels.size(); ++i) {
    const uint8_t l = volume.labels[i];
    if (l >= num_labels && l != core::kUnknownLabel)
      throw core::IoError(path, "voxel " + std::to_string(i) + " has label " + std::to_string(l) +
                                    ", but the dataset has " + std::to_string(num_labels) +
                                    " labels (0.." + std::to_string(num_labels - 1) +
                                    ", 255 unknown)");
  }
  if (const auto it = arrays.find("visible"); it != arrays.end()) {
    if (it->second.dtype != "<u1" || it->second.shape != labels.shape)
      throw core::IoError(path, "array \"visible\" must be uint8 with the shape of \"labels\"");
    *visible = it->second.as<uint8_t>();
  }
  return volume;
}

}  // namespace

core::Dataset readNativeDataset(const std::string& dir) {
  internal::requireDirectory(dir);
  const fs::path root(dir);
  const std::string json_path = (root / kDatasetFile).string();
  json doc;
  try {
    doc = json::parse(internal::readTextFile(json_path));
  } catch (const json::parse_error& e) {
    throw core::IoError(json_path, std::string("invalid JSON: ") + e.what());
  }
  const JsonFields top(doc, json_path, "");
  if (top.string("format") != kFormatName)
    top.fail("format",
             "must be \"" + std::string(kFormatName) + "\", got \"" + top.string("format") + "\"");
  const json& version = top.get("version");
  if (!version.is_number_integer() || version.get<int64_t>() != kFormatVersion)
    top.fail("version", "must be " + std::to_string(kFormatVersion) + ", got " + version.dump() +
                            " (this build reads version " + std::to_string(kFormatVersion) + ")");

  core::Dataset dataset;
  dataset.root = dir;
  dataset.name = top.has("name") ? top.string("name") : internal::baseName(root);
  const json& classes = top.get("classes");
  if (!classes.is_array() || classes.empty() || classes.size() > kMaxClasses)
    top.fail("classes", "must be an array of 1 to " + std::to_string(kMaxClasses) +
                            " class names (free space excluded)");
  for (const json& c : classes) {
    if (!c.is_string() || c.get<std::string>().empty())
      top.fail("classes", "must hold non-empty strings");
    dataset.labels.classes.push_back(c.get<std::string>());
  }
  if (top.has("bounds")) {
    const JsonFields b(top.get("bounds"), json_path, "bounds");
    const Eigen::Vector3d lo = b.vector3("min"), hi = b.vector3("max");
    if (!(lo.array() < hi.array()).all()) b.fail("", "min must be below max on every axis");
    dataset.bounds_m = std::make_pair(lo, hi);
  }

  const json& sensors = top.get("sensors");
  if (!sensors.is_array() || sensors.empty())
    top.fail("sensors", "must be a non-empty array of sensors");
  std::set<std::string> names, folders;
  for (size_t si = 0; si < sensors.size(); ++si) {
    const JsonFields s(sensors[si], json_path, "sensors[" + std::to_string(si) + "]");
    core::SensorInfo info;
    info.name = s.string("name");
    if (info.name.empty() || !names.insert(info.name).second)
      s.fail("name", "must be non-empty and unique, got \"" + info.name + "\"");
    info.model = s.has("model") ? s.string("model") : "";
    info.intrinsics.width = s.positiveInt("width");
    info.intrinsics.height = s.positiveInt("height");
    info.intrinsics.fx = s.positiveNumber("fx");
    info.intrinsics.fy = s.positiveNumber("fy");
    info.intrinsics.cx = s.finiteNumber("cx");
    info.intrinsics.cy = s.finiteNumber("cy");
    info.frame_rate_hz = s.positiveNumber("frame_rate_hz");
    info.stereo_baseline_m = s.has("stereo_baseline_m") ? s.finiteNumber("stereo_baseline_m") : 0;
    if (info.stereo_baseline_m < 0) s.fail("stereo_baseline_m", "must not be negative");
    const std::string folder = s.string("folder");
    if (!isSafeRelativeFolder(folder) ||
        !folders.insert(fs::path(folder).lexically_normal().string()).second)
      s.fail("folder", "must be a unique relative path inside the dataset, got \"" + folder + "\"");

    auto layout = std::make_shared<SensorLayout>();
    layout->folder = root / folder;
    layout->depth_scale = s.positiveNumber("depth_scale");
    if (s.has("depth_format")) {
      const std::string format = s.string("depth_format");
      if (format != "png16" && format != "float32")
        s.fail("depth_format", "must be \"png16\" or \"float32\", got \"" + format + "\"");
      layout->float_depth = format == "float32";
    }
    if (!internal::isValidDepthScale(layout->depth_scale))
      s.fail("depth_scale", "is too small (depth would overflow)");
    layout->width = info.intrinsics.width;
    layout->height = info.intrinsics.height;
    layout->num_classes = dataset.labels.classes.size();
    internal::requireDirectory(layout->folder);
    internal::requireDirectory(layout->folder / "depth");
    for (int ci = 0; ci < kNumChannels; ++ci)
      layout->present[ci] =
          internal::isDirectory(layout->folder / channelFolder(static_cast<Channel>(ci)));
    if (layout->present[static_cast<int>(Channel::kRight)] && info.stereo_baseline_m <= 0)
      s.fail("stereo_baseline_m", "must be positive for a sensor with right/ stereo images");

    std::vector<double> timestamps;
    std::vector<core::RigidTransform> poses;
    readTrajectory((layout->folder / kTrajectoryFile).string(), &timestamps, &poses);
    core::SensorStream::Loader loader = [layout](size_t i, const core::FrameParts& parts) {
      return loadNativeFrame(*layout, i, parts);
    };
    dataset.sensors.emplace_back(info, std::move(timestamps), std::move(poses), std::move(loader));
  }

  if (top.has("ground_truth")) {
    const std::string gt = top.string("ground_truth");
    if (!isSafeRelativeFolder(gt)) top.fail("ground_truth", "must be a relative path");
    const std::string gt_path = (root / gt).string();
    dataset.ground_truth =
        readGroundTruth(gt_path, dataset.labels.numLabels(), &dataset.ground_truth_visible);
  }
  return dataset;
}

// ---------------------------------------------------------------------------------------------
// Writing

namespace {

/// A folder name for a sensor: its name with characters outside [A-Za-z0-9._-] replaced.
std::string folderFor(const std::string& name, size_t index, std::set<std::string>* used) {
  std::string folder;
  for (char c : name)
    folder +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.') ? c : '_';
  if (folder.empty() || folder.find_first_not_of('.') == std::string::npos)
    folder = "sensor" + std::to_string(index);
  const std::string base = folder;
  for (int k = 2; !used->insert(folder).second; ++k) folder = base + "_" + std::to_string(k);
  return folder;
}

void writeLabelProbs(const std::string& path, const core::Image<float>& probs) {
  NpzWriter npz;
  npz.add("probs", {probs.height(), probs.width(), probs.channels()}, probs.storage());
  npz.write(path);
}

void writeFrameChannel(const fs::path& folder, Channel c, size_t i, const core::Frame& f) {
  const std::string path =
      (folder / channelFolder(c) / frameFileName(i, channelExtension(c))).string();
  switch (c) {
    case Channel::kIntensity:
      writePng(path, f.intensity);
      break;
    case Channel::kColor:
      writePng(path, f.color);
      break;
    case Channel::kLabels:
      writeLabelPng(path, f.labels);
      break;
    case Channel::kLabelProbs:
      writeLabelProbs(path, f.label_probs);
      break;
    case Channel::kRight:
      writePng(path, f.right_intensity);
      break;
    case Channel::kOutliers:
      writePng(path, f.outlier_mask);
      break;
  }
}

void createDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw core::IoError(dir.string(), "cannot create directory: " + ec.message());
}

void checkWritable(const core::Dataset& d) {
  auto fail = [](const std::string& why) {
    throw std::invalid_argument("writeNativeDataset: " + why);
  };
  if (d.labels.classes.empty() || d.labels.classes.size() > kMaxClasses)
    fail("the dataset needs 1 to " + std::to_string(kMaxClasses) + " classes, has " +
         std::to_string(d.labels.classes.size()));
  if (d.sensors.empty()) fail("the dataset has no sensors");
  std::set<std::string> names;
  for (const core::SensorStream& s : d.sensors) {
    if (s.info().name.empty() || !names.insert(s.info().name).second)
      fail("sensor names must be non-empty and unique, got \"" + s.info().name + "\"");
    if (s.size() == 0) fail("sensor '" + s.info().name + "' has no frames");
    s.info().intrinsics.validate("writeNativeDataset: sensor '" + s.info().name + "'");
    if (!(std::isfinite(s.info().frame_rate_hz) && s.info().frame_rate_hz > 0))
      fail("sensor '" + s.info().name + "' has a non-positive frame rate");
    if (!(std::isfinite(s.info().stereo_baseline_m) && s.info().stereo_baseline_m >= 0))
      fail("sensor '" + s.info().name + "' has a negative or non-finite stereo baseline");
    for (size_t i = 1; i < s.size(); ++i)
      if (!(s.timestamp(i) >= s.timestamp(i - 1)))
        fail("sensor '" + s.info().name + "' frame " + std::to_string(i) +
             ": timestamps must be finite and non-decreasing");
  }
  if (d.ground_truth) {
    d.ground_truth->grid.validate("writeNativeDataset: ground truth");
    if (d.ground_truth->labels.size() != static_cast<size_t>(d.ground_truth->grid.numVoxels()))
      fail("ground truth has " + std::to_string(d.ground_truth->labels.size()) +
           " labels for a grid of " + std::to_string(d.ground_truth->grid.numVoxels()) + " voxels");
  }
  if (d.bounds_m && !(d.bounds_m->first.array() < d.bounds_m->second.array()).all())
    fail("bounds: min must be below max on every axis");
}

}  // namespace

void writeNativeDataset(const core::Dataset& dataset, const std::string& dir, double depth_scale,
                        const std::function<void(size_t, size_t)>& progress) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0))
    throw std::invalid_argument("writeNativeDataset: depth_scale must be positive, got " +
                                std::to_string(depth_scale));
  checkWritable(dataset);
  std::error_code ec;
  if (fs::exists(dir, ec)) throw core::IoError(dir, "already exists (refusing to overwrite)");

  core::StagingDirectory staging(dir, /*replace_existing=*/false);
  size_t total = 0, done = 0;
  for (const core::SensorStream& s : dataset.sensors) total += s.size();

  json doc;
  doc["format"] = kFormatName;
  doc["version"] = kFormatVersion;
  doc["name"] = dataset.name;
  doc["classes"] = dataset.labels.classes;
  if (dataset.bounds_m) {
    const auto& [lo, hi] = *dataset.bounds_m;
    doc["bounds"] = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
  }
  doc["sensors"] = json::array();
  std::set<std::string> used_folders;
  for (size_t si = 0; si < dataset.sensors.size(); ++si) {
    const core::SensorStream& s = dataset.sensors[si];
    const core::SensorInfo& info = s.info();
    const std::string folder = folderFor(info.name, si, &used_folders);
    const fs::path out = staging.path() / folder;
    createDirectory(out / "depth");

    ChannelFlags present{};
    auto writeFrame = [&](size_t i, const core::Frame& f) {
      const std::string what =
          "writeNativeDataset: sensor '" + info.name + "' frame " + std::to_string(i);
      writeDepthPng((out / "depth" / frameFileName(i, ".png")).string(), f.depth_m, depth_scale);
      for (int ci = 0; ci < kNumChannels; ++ci) {
        const Channel c = static_cast<Channel>(ci);
        // The reader expects a channel on every frame or on none (a sensor property).
        if (hasChannel(f, c) != present[ci])
          throw std::invalid_argument(what + ": has " + (present[ci] ? "no " : "") +
                                      channelFolder(c) + " image, unlike frame 0");
        if (!present[ci]) continue;
        if (c == Channel::kLabels)
          checkPixelLabels(f.labels, dataset.labels.classes.size(), [&](const std::string& why) {
            throw std::invalid_argument(what + ": " + why);
          });
        if (c == Channel::kLabelProbs &&
            f.label_probs.channels() != static_cast<int>(dataset.labels.classes.size()))
          throw std::invalid_argument(
              what + ": label_probs has " + std::to_string(f.label_probs.channels()) +
              " channels, expected one per class (" + std::to_string(dataset.labels.classes.size()) + ")");
        writeFrameChannel(out, c, i, f);
      }
    };
    // Frame 0 fixes which channels the sensor has (and creates their folders) ...
    if (s.size() > 0) {
      const core::Frame f0 = s.load(0);  // validated against the sensor's size
      for (int ci = 0; ci < kNumChannels; ++ci) {
        const Channel c = static_cast<Channel>(ci);
        present[ci] = hasChannel(f0, c);
        if (present[ci]) createDirectory(out / channelFolder(c));
        if (c == Channel::kRight && present[ci] && info.stereo_baseline_m <= 0)
          throw std::invalid_argument("writeNativeDataset: sensor '" + info.name +
                                      "' has right stereo images but no positive stereo "
                                      "baseline");
      }
      writeFrame(0, f0);
      if (progress) progress(++done, total);
    }
    // ... then the others are produced (simulated or decoded) and encoded in parallel; each
    // writes only its own files, so the output does not depend on the order.
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    const int64_t n = static_cast<int64_t>(s.size());
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t i = 1; i < n; ++i) {
      if (failed) continue;  // stop early after an error; the first one is rethrown below
      try {
        writeFrame(static_cast<size_t>(i), s.load(static_cast<size_t>(i)));
      } catch (...) {
#pragma omp critical(semfuse_native_write_error)
        if (!error) error = std::current_exception();
        failed = true;
        continue;
      }
#pragma omp critical(semfuse_native_write_progress)
      if (progress) progress(++done, total);
    }
    if (error) std::rethrow_exception(error);
    std::string trajectory;
    for (size_t i = 0; i < s.size(); ++i) {
      trajectory += internal::formatExact(s.timestamp(i));
      const Eigen::Matrix4d m = s.pose(i).matrix();
      for (int k = 0; k < 16; ++k) trajectory += " " + internal::formatExact(m(k / 4, k % 4));
      trajectory += "\n";
    }
    core::writeTextFile(
        (out / kTrajectoryFile).string(),
        "# timestamp_s, then camera-to-world 4x4 row-major (m00 m01 ... m33)\n" + trajectory);

    const core::PinholeIntrinsics& k = info.intrinsics;
    doc["sensors"].push_back({{"name", info.name},
                              {"model", info.model},
                              {"width", k.width},
                              {"height", k.height},
                              {"fx", k.fx},
                              {"fy", k.fy},
                              {"cx", k.cx},
                              {"cy", k.cy},
                              {"frame_rate_hz", info.frame_rate_hz},
                              {"stereo_baseline_m", info.stereo_baseline_m},
                              {"depth_scale", depth_scale},
                              {"folder", folder}});
  }

  if (dataset.ground_truth) {
    const core::LabelVolume& gt = *dataset.ground_truth;
    for (uint8_t l : gt.labels)
      if (l >= dataset.labels.numLabels() && l != core::kUnknownLabel)
        throw std::invalid_argument("writeNativeDataset: ground truth holds label " +
                                    std::to_string(l) + ", but the dataset has " +
                                    std::to_string(dataset.labels.numLabels()) + " labels");
    NpzWriter npz;
    const Eigen::Vector3i& n = gt.grid.dims;
    npz.add("labels", {n.z(), n.y(), n.x()}, gt.labels);
    const Eigen::Vector3d& o = gt.grid.origin_m;
    npz.add("origin", {3}, std::vector<double>{o.x(), o.y(), o.z()});
    npz.add("voxel_size", {1}, std::vector<double>{gt.grid.voxel_size_m});
    if (!dataset.ground_truth_visible.empty()) {
      if (dataset.ground_truth_visible.size() != gt.labels.size())
        throw std::invalid_argument("writeNativeDataset: the visibility mask does not match the ground truth");
      npz.add("visible", {n.z(), n.y(), n.x()}, dataset.ground_truth_visible);
    }
    npz.write(staging.file(kGroundTruthFile));
    doc["ground_truth"] = kGroundTruthFile;
  }
  core::writeTextFile(staging.file(kDatasetFile), doc.dump(2) + "\n");
  staging.commit();
}

}  // namespace semfuse::io
