#pragma once
/// @file The one kind of PNG every depth and label image is — a single grey channel of 8 or 16
/// bits, not interlaced — decoded with libdeflate's whole-buffer inflate, which takes 0.3–0.6× the
/// time of the zlib stream that OpenCV's libpng uses. Frame decoding is most of what fusion of a
/// long sequence costs (docs/benchmarks.md). Every other image goes through OpenCV.

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>

namespace semfuse::io::internal {

/// A CV_8UC1 or CV_16UC1 matrix of the PNG in `data`, the same pixels cv::imdecode gives with
/// IMREAD_UNCHANGED; an empty matrix when the data is not such a PNG (another colour type or bit
/// depth, interlaced, transparency, not a PNG) or cannot be decoded (bad CRC or length, truncated,
/// corrupt deflate data), so that the caller decodes it with OpenCV, which reads every other kind
/// and reports what is wrong with a broken one.
cv::Mat decodeGreyPng(const uint8_t* data, size_t size);

}  // namespace semfuse::io::internal
