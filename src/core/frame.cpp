#include "core/frame.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfuse::core {

namespace {
template <typename T>
void checkSize(const Image<T>& img, int width, int height, const std::string& name,
               const std::string& what) {
  if (img.empty()) return;
  if (img.width() != width || img.height() != height)
    throw std::invalid_argument(what + ": " + name + " image is " + std::to_string(img.width()) +
                                "x" + std::to_string(img.height()) + ", expected " +
                                std::to_string(width) + "x" + std::to_string(height));
}
}  // namespace

void validateFrame(const Frame& frame, int width, int height, const std::string& what) {
  if (frame.depth_m.empty()) throw std::invalid_argument(what + ": frame has no depth image");
  checkSize(frame.depth_m, width, height, "depth", what);
  // First whether any value is bad, without branches (it vectorises; this runs for every frame
  // loaded), then which.
  const std::vector<float>& depth = frame.depth_m.storage();
  const float* p = depth.data();
  const size_t n = depth.size();
  int bad = 0;
  for (size_t i = 0; i < n; ++i) bad |= !((p[i] >= 0.f) & (p[i] <= std::numeric_limits<float>::max()));
  if (bad)
    for (const float d : depth)
      if (!std::isfinite(d) || d < 0)
        throw std::invalid_argument(what + ": depth contains " +
                                    std::string(std::isnan(d) ? "NaN" : (std::isinf(d) ? "infinite" : "negative")) +
                                    " values");
  checkSize(frame.intensity, width, height, "intensity", what);
  checkSize(frame.color, width, height, "colour", what);
  checkSize(frame.labels, width, height, "label", what);
  checkSize(frame.label_probs, width, height, "label-probability", what);
  checkSize(frame.right_intensity, width, height, "right stereo", what);
  checkSize(frame.outlier_mask, width, height, "outlier mask", what);
}

}  // namespace semfuse::core
