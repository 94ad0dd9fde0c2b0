#include "io/scannet.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "core/error.h"
#include "io/image_io.h"
#include "io/internal/cv_image.h"
#include "io/internal/files.h"
#include "io/internal/reader_util.h"
#include "io/internal/text.h"

namespace semfuse::io {

namespace fs = std::filesystem;

namespace {

constexpr double kExportDepthScale = 1000;  // exported depth PNGs are millimetres
constexpr double kFrameRateHz = 30;         // Structure sensor; exports carry no timestamps

const char* const kSensorName = "structure";  // ScanNet used Occipital Structure sensors

/// ScanNet marks frames with lost tracking by a pose full of -inf; such frames are skipped.
bool isLostTracking(const Eigen::Matrix4d& m) { return !m.allFinite(); }

}  // namespace

core::Dataset readScanNetExport(const std::string& dir) {
  internal::requireDirectory(dir);
  const fs::path root(dir);
  const std::string intrinsics_path = (root / "intrinsic" / "intrinsic_depth.txt").string();
  internal::requireDirectory(root / "depth");
  internal::requireDirectory(root / "pose");
  const std::vector<internal::NumberedFile> depth_files =
      internal::listNumberedFiles(root / "depth", "", ".png");
  if (depth_files.empty())
    throw core::IoError(dir,
                        "no frames found in " + (root / "depth").string() + " (expected N.png)");
  const Eigen::Matrix4d K4 = internal::readMatrix(intrinsics_path, 4, 4);

  std::vector<internal::RgbdFrameFiles> files;
  std::vector<double> timestamps;
  std::vector<core::RigidTransform> poses;
  for (const internal::NumberedFile& df : depth_files) {
    const std::string stem = df.path.stem().string();
    const std::string pose_path = (root / "pose" / (stem + ".txt")).string();
    const Eigen::Matrix4d m = internal::readMatrix(pose_path, 4, 4);
    if (isLostTracking(m)) continue;
    poses.push_back(core::RigidTransform::fromMatrix(m, pose_path));
    timestamps.push_back(static_cast<double>(df.number) / kFrameRateHz);
    files.push_back(
        {df.path.string(), internal::firstExistingFile(root / "color", stem, {".jpg", ".png"})});
  }
  if (files.empty())
    throw core::IoError(dir, "no frames found in " + dir + ": all " +
                                 std::to_string(depth_files.size()) +
                                 " poses are invalid (-inf: tracking lost)");

  const core::DepthImage first = readDepthPng(files.front().depth, kExportDepthScale);
  const core::PinholeIntrinsics intrinsics = internal::intrinsicsFromK(
      K4.topLeftCorner<3, 3>(), first.width(), first.height(), intrinsics_path);
  return internal::makeRealDataset(
      internal::baseName(root), dir,
      internal::makeRgbdFileStream(kSensorName, intrinsics, kFrameRateHz, kExportDepthScale,
                                   std::move(timestamps), std::move(poses), std::move(files)));
}

// -----------------------------------------------------------------------------------------------
// .sens files (ScanNet SensReader/c++/src/sensorData.h, version 4)

namespace {

enum ColorCompression : int32_t { kColorRaw = 0, kColorPng = 1, kColorJpeg = 2 };
enum DepthCompression : int32_t { kDepthRaw = 0, kDepthZlib = 1, kDepthOcci = 2 };

/// Bounds-checked little-endian reads, so that a truncated or garbled file produces an error
/// naming the file instead of reading garbage or allocating absurd buffers.
class SensFile {
 public:
  explicit SensFile(const std::string& path) : path_(path) {
    internal::requireFile(path);
    std::error_code ec;
    size_ = fs::file_size(path, ec);
    if (ec) throw core::IoError(path, "cannot determine file size: " + ec.message());
    in_.open(path, std::ios::binary);
    if (!in_) throw core::IoError(path, "cannot open file for reading");
  }

  uint64_t size() const { return size_; }
  uint64_t position() const { return pos_; }
  uint64_t remaining() const { return size_ - pos_; }

  void read(void* dst, uint64_t n, const std::string& what) {
    require(n, what);
    in_.read(static_cast<char*>(dst), static_cast<std::streamsize>(n));
    if (!in_) throw core::IoError(path_, "read error in " + what);
    pos_ += n;
  }
  template <typename T>
  T read(const std::string& what) {
    T v;
    read(&v, sizeof(T), what);
    return v;
  }
  void skip(uint64_t n, const std::string& what) {
    require(n, what);
    pos_ += n;
    in_.seekg(static_cast<std::streamoff>(pos_));
    if (!in_) throw core::IoError(path_, "seek error in " + what);
  }
  void seek(uint64_t pos, const std::string& what) {
    if (pos > size_) truncated(what);
    pos_ = pos;
    in_.seekg(static_cast<std::streamoff>(pos_));
    if (!in_) throw core::IoError(path_, "seek error in " + what);
  }
  Eigen::Matrix4d readMatrix4f(const std::string& what) {
    float m[16];
    read(m, sizeof(m), what);
    Eigen::Matrix4d out;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) out(r, c) = m[4 * r + c];  // row-major
    return out;
  }

 private:
  void require(uint64_t n, const std::string& what) {
    if (n > remaining()) truncated(what);
  }
  [[noreturn]] void truncated(const std::string& what) {
    throw core::IoError(path_, "truncated .sens file: it ends inside " + what + " (file has " +
                                   std::to_string(size_) + " bytes)");
  }

  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0;
  uint64_t pos_ = 0;
};

struct SensFrame {
  uint64_t color_offset = 0, color_bytes = 0;
  uint64_t depth_offset = 0, depth_bytes = 0;
};

struct SensLayout {
  std::string path;
  int32_t color_compression = kColorJpeg;
  int32_t depth_compression = kDepthZlib;
  int color_width = 0, color_height = 0;
  int depth_width = 0, depth_height = 0;
  double depth_shift = 1000;
  std::vector<SensFrame> frames;
};

std::string frameName(size_t i) { return "frame " + std::to_string(i); }

core::Frame loadSensFrame(const SensLayout& layout, size_t i, const core::FrameParts& parts) {
  const SensFrame& f = layout.frames.at(i);
  SensFile file(layout.path);
  const int w = layout.depth_width, h = layout.depth_height;
  const uint64_t depth_raw_bytes = uint64_t(w) * h * sizeof(uint16_t);
  std::vector<uint8_t> bytes(f.depth_bytes);
  file.seek(f.depth_offset, frameName(i) + " depth");
  file.read(bytes.data(), bytes.size(), frameName(i) + " depth");
  std::vector<uint16_t> raw(size_t(w) * h);
  if (layout.depth_compression == kDepthRaw) {
    std::memcpy(raw.data(), bytes.data(), depth_raw_bytes);  // size checked at open time
  } else {
    uLongf out_len = static_cast<uLongf>(depth_raw_bytes);
    const int rc = uncompress(reinterpret_cast<Bytef*>(raw.data()), &out_len, bytes.data(),
                              static_cast<uLong>(bytes.size()));
    if (rc == Z_BUF_ERROR)
      throw core::IoError(layout.path, frameName(i) + ": zlib depth decompresses to more than " +
                                           std::to_string(depth_raw_bytes) + " bytes (" +
                                           std::to_string(w) + "x" + std::to_string(h) +
                                           " uint16)");
    if (rc != Z_OK)
      throw core::IoError(layout.path, frameName(i) + ": corrupt zlib depth data (zlib error " +
                                           std::to_string(rc) + ")");
    if (out_len != depth_raw_bytes)
      throw core::IoError(layout.path, frameName(i) + ": zlib depth decompresses to " +
                                           std::to_string(out_len) + " bytes, expected " +
                                           std::to_string(depth_raw_bytes));
  }
  core::Frame frame;
  frame.depth_m = internal::depthFromU16(raw.data(), w, h, layout.depth_shift);

  if (parts.images && f.color_bytes > 0) {
    bytes.resize(f.color_bytes);
    file.seek(f.color_offset, frameName(i) + " colour");
    file.read(bytes.data(), bytes.size(), frameName(i) + " colour");
    core::ColorImage color;
    if (layout.color_compression == kColorRaw) {
      color = core::ColorImage(layout.color_width, layout.color_height, 3);
      std::memcpy(color.data(), bytes.data(), color.size());  // size checked at open time
    } else {
      const std::string what = frameName(i) + " colour";
      const cv::Mat m = internal::decodeMat(bytes, layout.path, what);
      if (m.cols != layout.color_width || m.rows != layout.color_height)
        throw core::IoError(layout.path, what + ": image is " + std::to_string(m.cols) + "x" +
                                             std::to_string(m.rows) + ", header says " +
                                             std::to_string(layout.color_width) + "x" +
                                             std::to_string(layout.color_height));
      color = internal::colorFromMat(m, layout.path + " " + what);
    }
    internal::attachColor(frame, color, w, h);
  }
  return frame;
}

/// Image dimensions in the header; bounded so that garbage cannot request huge buffers.
int readDimension(SensFile& file, const std::string& path, const std::string& what) {
  const uint32_t v = file.read<uint32_t>("the header (" + what + ")");
  if (v == 0 || v > 16384)
    throw core::IoError(path, "garbled header: " + what + " is " + std::to_string(v));
  return static_cast<int>(v);
}

}  // namespace

core::Dataset readScanNetSens(const std::string& sens_path) {
  SensFile file(sens_path);
  auto layout = std::make_shared<SensLayout>();
  layout->path = sens_path;

  const uint32_t version = file.read<uint32_t>("the header (version)");
  if (version != 4)
    throw core::IoError(sens_path,
                        "unsupported .sens version " + std::to_string(version) + " (expected 4)");
  const uint64_t name_len = file.read<uint64_t>("the header (sensor name length)");
  if (name_len > 4096)
    throw core::IoError(sens_path,
                        "garbled header: sensor name length " + std::to_string(name_len));
  file.skip(name_len, "the header (sensor name)");
  file.readMatrix4f("the header (colour intrinsics)");
  file.readMatrix4f("the header (colour extrinsics)");
  const Eigen::Matrix4d K_depth = file.readMatrix4f("the header (depth intrinsics)");
  file.readMatrix4f("the header (depth extrinsics)");
  layout->color_compression = file.read<int32_t>("the header (colour compression)");
  layout->depth_compression = file.read<int32_t>("the header (depth compression)");
  if (layout->depth_compression == kDepthOcci)
    throw core::IoError(sens_path,
                        "depth compression 'occi_ushort' is not supported "
                        "(only raw_ushort and zlib_ushort)");
  if (layout->depth_compression != kDepthRaw && layout->depth_compression != kDepthZlib)
    throw core::IoError(
        sens_path, "unknown depth compression type " + std::to_string(layout->depth_compression));
  if (layout->color_compression != kColorRaw && layout->color_compression != kColorPng &&
      layout->color_compression != kColorJpeg)
    throw core::IoError(
        sens_path, "unknown colour compression type " + std::to_string(layout->color_compression));
  layout->color_width = readDimension(file, sens_path, "colour width");
  layout->color_height = readDimension(file, sens_path, "colour height");
  layout->depth_width = readDimension(file, sens_path, "depth width");
  layout->depth_height = readDimension(file, sens_path, "depth height");
  layout->depth_shift = file.read<float>("the header (depth shift)");
  if (!internal::isValidDepthScale(layout->depth_shift))
    throw core::IoError(sens_path, "garbled header: depth shift " +
                                       std::to_string(layout->depth_shift) +
                                       " (expected a positive value such as 1000)");
  const uint64_t num_frames = file.read<uint64_t>("the header (frame count)");

  const core::PinholeIntrinsics intrinsics =
      internal::intrinsicsFromK(K_depth.topLeftCorner<3, 3>(), layout->depth_width,
                                layout->depth_height, sens_path + " (depth intrinsics)");

  // Index the payloads now (seeking past them) so that frames can be loaded lazily.
  const uint64_t raw_depth_bytes = uint64_t(layout->depth_width) * layout->depth_height * 2;
  const uint64_t raw_color_bytes = uint64_t(layout->color_width) * layout->color_height * 3;
  std::vector<double> timestamps;
  std::vector<uint64_t> timestamps_us;
  std::vector<core::RigidTransform> poses;
  for (uint64_t i = 0; i < num_frames; ++i) {
    const std::string what = frameName(i) + " of " + std::to_string(num_frames);
    const Eigen::Matrix4d m = file.readMatrix4f(what);
    file.read<uint64_t>(what);  // colour timestamp
    const uint64_t t_depth = file.read<uint64_t>(what);
    SensFrame f;
    f.color_bytes = file.read<uint64_t>(what);
    f.depth_bytes = file.read<uint64_t>(what);
    f.color_offset = file.position();
    file.skip(f.color_bytes, what + " colour data");
    f.depth_offset = file.position();
    file.skip(f.depth_bytes, what + " depth data");
    if (layout->depth_compression == kDepthRaw && f.depth_bytes != raw_depth_bytes)
      throw core::IoError(sens_path, frameName(i) + ": raw depth has " +
                                         std::to_string(f.depth_bytes) + " bytes, expected " +
                                         std::to_string(raw_depth_bytes));
    if (layout->color_compression == kColorRaw && f.color_bytes != 0 &&
        f.color_bytes != raw_color_bytes)
      throw core::IoError(sens_path, frameName(i) + ": raw colour has " +
                                         std::to_string(f.color_bytes) + " bytes, expected " +
                                         std::to_string(raw_color_bytes));
    if (f.depth_bytes == 0)
      throw core::IoError(sens_path, frameName(i) + ": frame has no depth data");
    if (isLostTracking(m)) continue;
    poses.push_back(core::RigidTransform::fromMatrix(m, sens_path + " " + frameName(i)));
    timestamps_us.push_back(t_depth);
    timestamps.push_back(static_cast<double>(i) / kFrameRateHz);
    layout->frames.push_back(f);
  }
  if (layout->frames.empty())
    throw core::IoError(sens_path, num_frames == 0
                                       ? "no frames found in " + sens_path
                                       : "no frames found in " + sens_path + ": all " +
                                             std::to_string(num_frames) +
                                             " poses are invalid (-inf: tracking lost)");
  // Recorded timestamps are microseconds; files written without them hold zeros, in which case
  // the frame index at 30 Hz stands in.
  bool have_timestamps = true;
  for (uint64_t t : timestamps_us) have_timestamps = have_timestamps && t != 0;
  if (have_timestamps)
    for (size_t i = 0; i < timestamps.size(); ++i) timestamps[i] = timestamps_us[i] * 1e-6;

  core::SensorInfo info;
  info.name = kSensorName;
  info.model = "real";
  info.intrinsics = intrinsics;
  info.frame_rate_hz = kFrameRateHz;
  core::SensorStream::Loader loader = [layout](size_t i, const core::FrameParts& parts) {
    return loadSensFrame(*layout, i, parts);
  };
  return internal::makeRealDataset(
      fs::path(sens_path).stem().string(), sens_path,
      core::SensorStream(info, std::move(timestamps), std::move(poses), std::move(loader)));
}

}  // namespace semfuse::io
