#pragma once
/// @file Conversions between OpenCV matrices and core::Image at the file boundary (OpenCV stays
/// private to io). Shared by image_io.cpp and the .sens reader, which decodes in memory.

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/image.h"
#include "io/internal/png_encoder.h"

namespace semfuse::io::internal {

/// "8-bit 3-channel", "16-bit single-channel", "32-bit float 1-channel", ...
std::string describeMat(const cv::Mat& m);

/// Throws core::IoError(path, "image is WxH, expected W'xH'") when expected_width > 0 and the
/// size differs.
void checkImageSize(const cv::Mat& m, int expected_width, int expected_height,
                    const std::string& path);

/// Reads an image with OpenCV, unchanged (bit depth and channels kept). Throws core::IoError
/// if the file is missing or cannot be decoded.
cv::Mat readMat(const std::string& path);
/// Decodes an in-memory PNG/JPEG, unchanged; `what` names the source in errors
/// (e.g. "scene.sens frame 3 colour").
cv::Mat decodeMat(const std::vector<uint8_t>& bytes, const std::string& path,
                  const std::string& what);

/// True if `scale` (16-bit depth units per metre) is positive, finite and large enough that
/// 65535 / scale is a finite float, so that converted depth can never be infinite.
bool isValidDepthScale(double scale);

/// Converts a 16-bit depth map to metres: value / scale, with 0 and 65535 invalid (stored as 0).
/// Division in double keeps value / scale exactly the float nearest to the true quotient.
core::DepthImage depthFromU16(const uint16_t* values, int width, int height, double scale);

/// Converts an 8-bit 1-, 3- (BGR) or 4-channel (BGRA) matrix to RGB. Throws core::IoError(path)
/// naming the actual format otherwise.
core::ColorImage colorFromMat(const cv::Mat& m, const std::string& path);

/// Encodes `m` with OpenCV in the format of `extension` (".tiff") and writes it atomically to
/// `path`; throws core::IoError on failure.
void writeEncodedMat(const std::string& path, const cv::Mat& m, const std::string& extension);
/// Encodes `pixels` as PNG (png_encoder.h) and writes them atomically to `path`.
void writePngFile(const std::string& path, const PngPixels& pixels);

}  // namespace semfuse::io::internal
