#pragma once
/// @file The one kind of PNG every depth and label image is — a single grey channel of 8 or 16
/// bits, not interlaced — decoded with libdeflate's whole-buffer inflate: 0.35–0.56× the time
/// OpenCV (libpng on zlib's stream inflate) takes for a 640×480 label or depth frame. Decoding
/// the frames was a third of what fusing a long sequence cost (docs/benchmarks.md). Every other
/// image goes through OpenCV.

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
