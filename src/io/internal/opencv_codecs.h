#pragma once
/// @file OpenCV's image codecs (JPEG, TIFF, colour and other PNGs), loaded on first use from a
/// plugin beside libsemfuse_io (libsemfuse_opencv_codecs.so, built from src/io/plugin/): Debian's
/// libopencv_imgcodecs pulls in GDAL, GDCM, OpenEXR, Poppler and ~140 other libraries, 0.11 s of
/// every start-up, and reading and writing the grey PNGs of depth and labels (grey_png.h,
/// png_encoder.h) needs none of it.

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace semfuse::io::internal {

/// The plugin's entry points; it is built with this library, so the C++ types are shared.
struct OpenCvCodecs {
  /// cv::imdecode(bytes, IMREAD_UNCHANGED): empty when the data is no image it reads; may throw
  /// cv::Exception.
  cv::Mat (*decode)(const std::vector<uint8_t>& bytes);
  /// cv::imencode(extension, m, buf); may throw cv::Exception.
  bool (*encode)(const std::string& extension, const cv::Mat& m, std::vector<uint8_t>* buf);
};

/// The codecs, loaded on the first call (once, thread-safe). Throws core::IoError naming `path`
/// (the file being read or written) when the plugin cannot be loaded.
const OpenCvCodecs& openCvCodecs(const std::string& path);

}  // namespace semfuse::io::internal

/// The plugin's one exported symbol.
extern "C" const semfuse::io::internal::OpenCvCodecs* semfuseOpenCvCodecs();
