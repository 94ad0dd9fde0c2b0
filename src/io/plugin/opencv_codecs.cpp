// The plugin libsemfuse_opencv_codecs.so: OpenCV's image codecs behind the function table of
// io/internal/opencv_codecs.h, so that only a program that reads or writes a format besides grey
// PNG loads libopencv_imgcodecs and its dependencies.
#include "io/internal/opencv_codecs.h"

#include <opencv2/imgcodecs.hpp>

namespace {

cv::Mat decode(const std::vector<uint8_t>& bytes) { return cv::imdecode(bytes, cv::IMREAD_UNCHANGED); }

bool encode(const std::string& extension, const cv::Mat& m, std::vector<uint8_t>* buf) {
  return cv::imencode(extension, m, *buf);
}

const semfuse::io::internal::OpenCvCodecs kCodecs{decode, encode};

}  // namespace

extern "C" __attribute__((visibility("default"))) const semfuse::io::internal::OpenCvCodecs* semfuseOpenCvCodecs() {
  return &kCodecs;
}
