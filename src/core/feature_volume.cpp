#include "core/feature_volume.h"

#include <cmath>

namespace semfuse::core {

std::vector<float> FeatureVolume::features() const {
  std::vector<float> out(sum.size(), 0.f);
  const int64_t n = static_cast<int64_t>(count.size());
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v) {
    if (count[v] == 0) continue;
    const float* s = &sum[v * kNumFeatures];
    float* o = &out[v * kNumFeatures];
    const float inv = 1.f / static_cast<float>(count[v]);
    // Depth patch, gradient statistics, isolation and depth: means over the observing frames.
    constexpr int kNcc = kNccFeatures.first;
    for (int k = 0; k < kNcc; ++k) o[k] = s[k] * inv;
    for (int k = kIsolationFeatures.first; k < kNumFeatures; ++k) o[k] = s[k] * inv;
    // NCC: mean and std over the frames with a valid NCC (sum and sum of squares stored).
    if (ncc_count[v] > 0) {
      const float mean = s[kNcc] / static_cast<float>(ncc_count[v]);
      const float var = s[kNcc + 1] / static_cast<float>(ncc_count[v]) - mean * mean;
      o[kNcc] = mean;
      o[kNcc + 1] = std::sqrt(std::max(0.f, var));
    }
  }
  return out;
}

std::vector<float> FeatureVolume::meanDepth() const {
  std::vector<float> out(count.size(), 0.f);
  for (size_t v = 0; v < count.size(); ++v)
    if (count[v] > 0)
      out[v] = sum[v * kNumFeatures + kMeasuredDepthFeatures.first] / static_cast<float>(count[v]);
  return out;
}

}  // namespace semfuse::core
