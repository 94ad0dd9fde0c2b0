#include "fusion/scene_bounds.h"

#include <algorithm>
#include <exception>
#include <limits>
#include <stdexcept>

namespace semfuse::fusion {

std::pair<Eigen::Vector3d, Eigen::Vector3d> estimateSceneBounds(
    const std::vector<const core::SensorStream*>& sensors, const BoundsOptions& options) {
  std::vector<float> xs, ys, zs;
  const double max_depth =
      options.max_depth_m > 0 ? options.max_depth_m : std::numeric_limits<double>::max();
  const int stride = std::max(1, options.pixel_stride);
  for (const core::SensorStream* sensor : sensors) {
    const core::PinholeIntrinsics& K = sensor->info().intrinsics;
    const int64_t step = std::max(1, options.frame_step);
    const int64_t n = (static_cast<int64_t>(sensor->size()) + step - 1) / step;
    std::vector<std::vector<Eigen::Vector3f>> per_frame(static_cast<size_t>(n));
    // Decoding dominates: load frames in parallel. An exception (a bad file) is rethrown on
    // the calling thread once the loop has finished.
    std::exception_ptr error;
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t i = 0; i < n; ++i) {
      try {
        const core::Frame frame = sensor->load(static_cast<size_t>(i * step));
        std::vector<Eigen::Vector3f>& pts = per_frame[i];
        for (int v = 0; v < frame.depth_m.height(); v += stride)
          for (int u = 0; u < frame.depth_m.width(); u += stride) {
            const double d = frame.depth_m(u, v);
            if (d < options.min_depth_m || d > max_depth) continue;
            pts.push_back((frame.T_world_camera * K.unproject(u, v, d)).cast<float>());
          }
        // The camera centres belong to the scene too: free space is carved up to them.
        pts.push_back(frame.T_world_camera.translation().cast<float>());
      } catch (...) {
#pragma omp critical(semfuse_bounds_error)
        if (!error) error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
    for (const auto& pts : per_frame)
      for (const Eigen::Vector3f& p : pts) {
        xs.push_back(p.x());
        ys.push_back(p.y());
        zs.push_back(p.z());
      }
  }
  if (xs.size() <= 2 * sensors.size())
    throw std::invalid_argument("estimateSceneBounds: no frame has valid depth");
  Eigen::Vector3d lo, hi;
  std::vector<float>* axes[3] = {&xs, &ys, &zs};
  for (int a = 0; a < 3; ++a) {
    std::vector<float>& values = *axes[a];
    const size_t n = values.size();
    const size_t k_lo = static_cast<size_t>(options.outlier_fraction * (n - 1));
    const size_t k_hi = n - 1 - k_lo;
    std::nth_element(values.begin(), values.begin() + k_lo, values.end());
    lo[a] = values[k_lo];
    std::nth_element(values.begin(), values.begin() + k_hi, values.end());
    hi[a] = values[k_hi];
  }
  lo.array() -= options.margin_m;
  hi.array() += options.margin_m;
  return {lo, hi};
}

}  // namespace semfuse::fusion
