#include "io/internal/cv_image.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/atomic_file.h"
#include "io/internal/files.h"
#include "io/internal/grey_png.h"
#include "io/internal/opencv_codecs.h"

namespace semfuse::io::internal {

std::string describeMat(const cv::Mat& m) {
  std::string depth;
  switch (m.depth()) {
    case CV_8U:
      depth = "8-bit";
      break;
    case CV_8S:
      depth = "8-bit signed";
      break;
    case CV_16U:
      depth = "16-bit";
      break;
    case CV_16S:
      depth = "16-bit signed";
      break;
    case CV_32S:
      depth = "32-bit integer";
      break;
    case CV_32F:
      depth = "32-bit float";
      break;
    case CV_64F:
      depth = "64-bit float";
      break;
    default:
      depth = "unknown-depth";
      break;
  }
  const int c = m.channels();
  return depth + " " + (c == 1 ? std::string("single-channel") : std::to_string(c) + "-channel");
}

void checkImageSize(const cv::Mat& m, int expected_width, int expected_height,
                    const std::string& path) {
  if (expected_width <= 0) return;
  if (m.cols != expected_width || m.rows != expected_height)
    throw core::IoError(path, "image is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                  ", expected " + std::to_string(expected_width) + "x" +
                                  std::to_string(expected_height));
}

namespace {

/// The grey-PNG fast path, else OpenCV; errors name `path`, after `prefix`, with `why_empty`
/// when OpenCV returns nothing.
cv::Mat decodeBytes(const std::vector<uint8_t>& bytes, const std::string& path, const std::string& prefix,
                    const char* why_empty) {
  cv::Mat m = decodeGreyPng(bytes.data(), bytes.size());
  if (!m.empty()) return m;
  try {
    if (!bytes.empty()) m = openCvCodecs(path).decode(bytes);
  } catch (const cv::Exception& e) {
    throw core::IoError(path, prefix + "cannot decode image: " + e.msg);
  }
  if (m.empty()) throw core::IoError(path, prefix + "cannot decode image " + why_empty);
  return m;
}

}  // namespace

cv::Mat readMat(const std::string& path) {
  requireFile(path);
  // One read of the whole file (an istreambuf_iterator copy went byte by byte).
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw core::IoError(path, "cannot read file");
  const std::streamoff size = in.tellg();
  if (size < 0) throw core::IoError(path, "cannot read file");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) throw core::IoError(path, "cannot read file");
  return decodeBytes(bytes, path, "", "(unreadable, corrupt or not a PNG/JPEG)");
}

cv::Mat decodeMat(const std::vector<uint8_t>& bytes, const std::string& path,
                  const std::string& what) {
  return decodeBytes(bytes, path, what + ": ", "(corrupt data)");
}

bool isValidDepthScale(double scale) {
  return std::isfinite(scale) && scale > 0 &&
         65535.0 / scale <= static_cast<double>(std::numeric_limits<float>::max());
}

core::DepthImage depthFromU16(const uint16_t* values, int width, int height, double scale) {
  // 0 and 0xFFFF (no measurement) become 0 by a multiplication rather than a branch or select,
  // which kept the loop from vectorising (metres ≥ 0, so the product is +0 exactly).
  return core::DepthImage::generated(width, height, 1, [values, scale](size_t i) {
    const uint16_t v = values[i];
    return static_cast<float>(v / scale) * static_cast<float>(v != 0xFFFF);
  });
}

core::ColorImage colorFromMat(const cv::Mat& m, const std::string& path) {
  if (m.depth() != CV_8U || (m.channels() != 1 && m.channels() != 3 && m.channels() != 4))
    throw core::IoError(path, "expected 8-bit colour or grey image, got " + describeMat(m));
  cv::Mat rgb;
  if (m.channels() == 1)
    cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB);
  else if (m.channels() == 3)
    cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  else
    cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB);
  core::ColorImage out(rgb.cols, rgb.rows, 3);
  for (int v = 0; v < rgb.rows; ++v)
    std::copy(rgb.ptr<uint8_t>(v), rgb.ptr<uint8_t>(v) + 3 * rgb.cols, out.row(v));
  return out;
}

namespace {

void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  core::writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw core::IoError(path, "cannot open file for writing");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw core::IoError(path, "write failed (disk full?)");
  });
}

}  // namespace

void writePngFile(const std::string& path, const PngPixels& pixels) { writeBytes(path, encodePng(pixels)); }

void writeEncodedMat(const std::string& path, const cv::Mat& m, const std::string& extension) {
  std::vector<uint8_t> buf;
  // Encoding in memory keeps the temporary file's name free of the extension that
  // cv::imwrite would need to pick the format.
  bool ok = false;
  try {
    ok = openCvCodecs(path).encode(extension, m, &buf);
  } catch (const cv::Exception& e) {
    throw core::IoError(path, "cannot encode " + extension + ": " + e.msg);
  }
  if (!ok) throw core::IoError(path, "cannot encode " + extension);
  writeBytes(path, buf);
}

}  // namespace semfuse::io::internal
