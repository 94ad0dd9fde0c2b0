#include "io/image_io.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/error.h"
#include "core/frame.h"
#include "io/internal/cv_image.h"

namespace semfuse::io {

namespace {

void checkScale(double scale, const char* function) {
  if (!internal::isValidDepthScale(scale))
    throw std::invalid_argument(
        std::string(function) +
        ": depth scale must be positive and finite (and above 1e-34), got " +
        std::to_string(scale));
}

}  // namespace

core::DepthImage readDepthPng(const std::string& path, double scale, int expected_width,
                              int expected_height) {
  checkScale(scale, "readDepthPng");
  cv::Mat m = internal::readMat(path);
  if (m.type() != CV_16UC1)
    throw core::IoError(path,
                        "expected 16-bit single-channel PNG, got " + internal::describeMat(m));
  internal::checkImageSize(m, expected_width, expected_height, path);
  if (!m.isContinuous()) m = m.clone();
  return internal::depthFromU16(m.ptr<uint16_t>(), m.cols, m.rows, scale);
}

core::DepthImage readDepthFloat(const std::string& path, int expected_width,
                                int expected_height) {
  cv::Mat m = internal::readMat(path);
  if (m.type() != CV_32FC1)
    throw core::IoError(path, "expected 32-bit float single-channel depth, got " +
                                  internal::describeMat(m));
  internal::checkImageSize(m, expected_width, expected_height, path);
  core::DepthImage depth(m.cols, m.rows, 1);
  for (int v = 0; v < m.rows; ++v) {
    const float* row = m.ptr<float>(v);
    for (int u = 0; u < m.cols; ++u) {
      const float d = row[u];
      if (!std::isfinite(d) || d < 0)
        throw core::IoError(path, std::string("depth is ") +
                                      (std::isnan(d) ? "NaN" : std::isinf(d) ? "infinite" : "negative") +
                                      " at pixel (" + std::to_string(u) + ", " +
                                      std::to_string(v) + "); invalid depth must be stored as 0");
      depth(u, v) = d;
    }
  }
  return depth;
}

void writeDepthFloat(const std::string& path, const core::DepthImage& depth_m) {
  if (depth_m.empty() || depth_m.channels() != 1)
    throw std::invalid_argument("writeDepthFloat(" + path +
                                "): expected a non-empty single-channel depth image");
  cv::Mat m(depth_m.height(), depth_m.width(), CV_32FC1);
  std::copy(depth_m.data(), depth_m.data() + depth_m.size(), m.ptr<float>());
  internal::writeEncodedMat(path, m, ".tiff");
}

void writeDepthPng(const std::string& path, const core::DepthImage& depth_m, double scale) {
  checkScale(scale, "writeDepthPng");
  if (depth_m.empty() || depth_m.channels() != 1)
    throw std::invalid_argument("writeDepthPng(" + path +
                                "): expected a non-empty single-channel depth image");
  std::vector<uint16_t> values(depth_m.size());
  const float* in = depth_m.data();
  uint16_t* out = values.data();
  for (size_t i = 0; i < depth_m.size(); ++i) {
    const double d = in[i];
    if (!std::isfinite(d) || d <= 0) {
      out[i] = 0;
      continue;
    }
    // 65535 is the "invalid" marker of 7-Scenes and of readDepthPng, so valid depth saturates
    // one below it.
    const double v = std::round(d * scale);
    out[i] = static_cast<uint16_t>(std::min(v, 65534.0));
  }
  internal::writePngFile(path, {values.data(), depth_m.width(), depth_m.height(), 1, 16});
}

core::ColorImage readColorImage(const std::string& path, int expected_width, int expected_height) {
  const cv::Mat m = internal::readMat(path);
  internal::checkImageSize(m, expected_width, expected_height, path);
  return internal::colorFromMat(m, path);
}

core::GrayImage readGrayImage(const std::string& path, int expected_width, int expected_height) {
  const cv::Mat m = internal::readMat(path);
  internal::checkImageSize(m, expected_width, expected_height, path);
  if (m.type() == CV_8UC1) {
    core::GrayImage out(m.cols, m.rows, 1);
    for (int v = 0; v < m.rows; ++v)
      std::copy(m.ptr<uint8_t>(v), m.ptr<uint8_t>(v) + m.cols, out.row(v));
    return out;
  }
  // Same luma as toGray(), so that intensity read from a colour file matches intensity
  // derived from a colour frame.
  return toGray(internal::colorFromMat(m, path));
}

core::LabelImage readLabelPng(const std::string& path, int expected_width, int expected_height) {
  const cv::Mat m = internal::readMat(path);
  if (m.type() != CV_8UC1 && m.type() != CV_16UC1)
    throw core::IoError(
        path, "expected 8- or 16-bit single-channel label PNG, got " + internal::describeMat(m));
  internal::checkImageSize(m, expected_width, expected_height, path);
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  if (c.depth() == CV_8U) {
    const uint8_t* src = c.ptr<uint8_t>();
    return core::LabelImage::generated(c.cols, c.rows, 1, [src](size_t i) {
      return src[i] == 255 ? core::kNoLabel : uint16_t(src[i]);
    });
  }
  const uint16_t* src = c.ptr<uint16_t>();
  return core::LabelImage::generated(c.cols, c.rows, 1, [src](size_t i) { return src[i]; });
}

void writePng(const std::string& path, const core::Image<uint8_t>& image) {
  if (image.empty() || (image.channels() != 1 && image.channels() != 3))
    throw std::invalid_argument("writePng(" + path +
                                "): expected a non-empty 1- or 3-channel image, got " +
                                std::to_string(image.channels()) + " channels");
  internal::writePngFile(path, {image.data(), image.width(), image.height(), image.channels(), 8});
}

void writeLabelPng(const std::string& path, const core::LabelImage& labels) {
  if (labels.empty() || labels.channels() != 1)
    throw std::invalid_argument("writeLabelPng(" + path +
                                "): expected a non-empty single-channel label image");
  internal::writePngFile(path, {labels.data(), labels.width(), labels.height(), 1, 16});
}

core::GrayImage toGray(const core::ColorImage& rgb) {
  if (rgb.empty()) return {};
  if (rgb.channels() != 3)
    throw std::invalid_argument("toGray: expected a 3-channel RGB image, got " +
                                std::to_string(rgb.channels()) + " channels");
  core::GrayImage gray(rgb.width(), rgb.height(), 1);
  const uint8_t* in = rgb.data();
  uint8_t* out = gray.data();
  for (size_t i = 0; i < gray.size(); ++i, in += 3) {
    // BT.601 luma in fixed point (weights ×1000), rounded to nearest.
    out[i] = static_cast<uint8_t>((299u * in[0] + 587u * in[1] + 114u * in[2] + 500u) / 1000u);
  }
  return gray;
}

core::ColorImage resizeNearest(const core::ColorImage& rgb, int width, int height) {
  if (rgb.empty()) throw std::invalid_argument("resizeNearest: input image is empty");
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("resizeNearest: target size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  const int c = rgb.channels();
  core::ColorImage out(width, height, c);
  // Source pixel whose footprint contains the target pixel centre (pixel centres at integers).
  std::vector<int> src_u(width);
  for (int u = 0; u < width; ++u)
    src_u[u] = std::min(rgb.width() - 1, static_cast<int>((u + 0.5) * rgb.width() / width));
  for (int v = 0; v < height; ++v) {
    const int sv = std::min(rgb.height() - 1, static_cast<int>((v + 0.5) * rgb.height() / height));
    const uint8_t* src = rgb.row(sv);
    uint8_t* dst = out.row(v);
    for (int u = 0; u < width; ++u)
      for (int k = 0; k < c; ++k) dst[u * c + k] = src[src_u[u] * c + k];
  }
  return out;
}

}  // namespace semfuse::io

namespace semfuse::io {

namespace {
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
/// Hershey fonts are specified by a scale of their ~22-pixel-high capitals.
double fontScale(double height_px) { return height_px / 22.0; }
}  // namespace

int textWidth(const std::string& text, double height_px) {
  int baseline = 0;
  const double scale = fontScale(height_px);
  return cv::getTextSize(text, kFont, scale, std::max(1, static_cast<int>(std::lround(scale * 1.5))), &baseline).width;
}

int drawText(core::ColorImage& rgb, const std::string& text, int left, int baseline, double height_px,
             const std::array<uint8_t, 3>& colour) {
  if (rgb.channels() != 3) throw std::invalid_argument("drawText: expected an RGB image");
  cv::Mat view(rgb.height(), rgb.width(), CV_8UC3, rgb.data());
  const double scale = fontScale(height_px);
  const int thickness = std::max(1, static_cast<int>(std::lround(scale * 1.5)));
  cv::putText(view, text, {left, baseline}, kFont, scale, cv::Scalar(colour[0], colour[1], colour[2]), thickness,
              cv::LINE_AA);
  return textWidth(text, height_px);
}

}  // namespace semfuse::io
