#include "fusion/feature_extractor.h"

#include "fusion/internal/block_culling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::fusion {

namespace {

constexpr float kDepthClamp = 3.f;  ///< |(D − z)/δ| saturates here; also the "no depth" value

/// Per-pixel mean and standard deviation of `img` over a (2r+1)² window (clipped at borders).
void windowStats(const std::vector<float>& img, int w, int h, int r, std::vector<float>* mean,
                 std::vector<float>* stddev) {
  mean->assign(img.size(), 0.f);
  stddev->assign(img.size(), 0.f);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      double s = 0, s2 = 0;
      int n = 0;
      for (int dv = -r; dv <= r; ++dv)
        for (int du = -r; du <= r; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          const double g = img[static_cast<size_t>(y) * w + x];
          s += g;
          s2 += g * g;
          ++n;
        }
      const double m = s / n;
      (*mean)[static_cast<size_t>(v) * w + u] = static_cast<float>(m);
      (*stddev)[static_cast<size_t>(v) * w + u] = static_cast<float>(std::sqrt(std::max(0.0, s2 / n - m * m)));
    }
}

/// Per pixel, 1 where its depth is valid and differs from every valid 8-neighbour's by more
/// than kIsolatedDepthFraction of its own (neighbours outside the image do not count): an
/// isolated outlier disagrees with all of its neighbours, a pixel on a depth edge or a slanted
/// surface agrees with some of them.
std::vector<uint8_t> isolatedPixels(const float* depth, int w, int h, float min_depth, float max_depth) {
  std::vector<uint8_t> isolated(static_cast<size_t>(w) * h, 0);
  const auto valid = [&](float d) { return d >= min_depth && d <= max_depth; };
#pragma omp parallel for schedule(static)
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float d = depth[static_cast<size_t>(v) * w + u];
      if (!valid(d)) continue;
      const float tolerance = core::kIsolatedDepthFraction * d;
      bool agrees = false;
      for (int dv = -1; dv <= 1 && !agrees; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int x = u + du, y = v + dv;
          if ((du == 0 && dv == 0) || x < 0 || y < 0 || x >= w || y >= h) continue;
          const float n = depth[static_cast<size_t>(y) * w + x];
          if (valid(n) && std::abs(n - d) <= tolerance) {
            agrees = true;
            break;
          }
        }
      isolated[static_cast<size_t>(v) * w + u] = agrees ? 0 : 1;
    }
  return isolated;
}

}  // namespace

void FeatureExtractor::extract(const core::Frame& frame, const core::PinholeIntrinsics& K,
                               double stereo_baseline_m, core::FeatureVolume* features) const {
  const char* fn = "FeatureExtractor::extract";
  if (!features) throw std::invalid_argument(std::string(fn) + ": no output volume");
  const int w = K.width, h = K.height;
  if (frame.depth_m.width() != w || frame.depth_m.height() != h)
    throw std::invalid_argument(std::string(fn) + ": depth image size does not match the intrinsics");
  const bool stereo = !frame.right_intensity.empty() && !frame.intensity.empty();
  if (stereo && !(stereo_baseline_m > 0))
    throw std::invalid_argument(std::string(fn) + ": frame has a right image but the stereo baseline is not positive");
  const core::Grid& grid = features->grid;
  const float band = static_cast<float>(options_.band_voxels * grid.voxel_size_m);
  const float max_depth = options_.max_depth_m > 0 ? static_cast<float>(options_.max_depth_m)
                                                   : std::numeric_limits<float>::max();
  const float min_depth = static_cast<float>(std::max(options_.min_depth_m, 1e-6));

  // Per-frame images: gradient norm and its 3×3 statistics; 5×5 statistics of both views.
  const size_t npix = static_cast<size_t>(w) * h;
  std::vector<float> left(npix, 0.f), right;
  if (!frame.intensity.empty())
    for (size_t i = 0; i < npix; ++i) left[i] = frame.intensity.data()[i];
  std::vector<float> grad(npix, 0.f);
  if (!frame.intensity.empty()) {
#pragma omp parallel for schedule(static)
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const auto at = [&](int x, int y) { return left[static_cast<size_t>(std::clamp(y, 0, h - 1)) * w + std::clamp(x, 0, w - 1)]; };
        const float gx = 0.5f * (at(u + 1, v) - at(u - 1, v));
        const float gy = 0.5f * (at(u, v + 1) - at(u, v - 1));
        grad[static_cast<size_t>(v) * w + u] = std::sqrt(gx * gx + gy * gy);
      }
  }
  std::vector<float> grad_mean, grad_std, left_mean, left_std, right_mean, right_std;
  windowStats(grad, w, h, 1, &grad_mean, &grad_std);
  if (stereo) {
    right.assign(npix, 0.f);
    for (size_t i = 0; i < npix; ++i) right[i] = frame.right_intensity.data()[i];
    windowStats(left, w, h, 2, &left_mean, &left_std);
    windowStats(right, w, h, 2, &right_mean, &right_std);
  }

  const core::RigidTransform T_cw = frame.T_world_camera.inverse();
  const Eigen::Matrix3f R = T_cw.rotation().cast<float>();
  const Eigen::Vector3f t = T_cw.translation().cast<float>();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float fb = static_cast<float>(K.fx * stereo_baseline_m);
  const float* depth = frame.depth_m.data();
  const std::vector<uint8_t> isolated = isolatedPixels(depth, w, h, min_depth, max_depth);
  const float inv_band = 1.f / band;
  const internal::BlockCuller culler(grid, frame.depth_m, K, T_cw, band, min_depth, max_depth,
                                     /*need_free=*/true);
  const float vs = static_cast<float>(grid.voxel_size_m);
  const Eigen::Vector3f step_x = R.col(0) * vs;

  auto visit = [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
    for (int k = lo.z(); k < hi.z(); ++k)
      for (int j = lo.y(); j < hi.y(); ++j) {
        Eigen::Vector3f p = R * grid.voxelCenter(lo.x(), j, k).cast<float>() + t;
        int64_t idx = grid.index(lo.x(), j, k);
        for (int i = lo.x(); i < hi.x(); ++i, ++idx, p += step_x) {
          const float z = p.z();
          if (z < min_depth) continue;
          const float uf = fx * p.x() / z + cx + 0.5f, vf = fy * p.y() / z + cy + 0.5f;
          if (!(uf >= 0.f && vf >= 0.f && uf < w && vf < h)) continue;
          const int u = static_cast<int>(uf), v = static_cast<int>(vf);
          const float D = depth[static_cast<size_t>(v) * w + u];
          if (!(D >= min_depth && D <= max_depth) || D - z < -band) continue;
          // Same voxels as the integrator's updates: band or free space in front of it.
          float* s = &features->sum[idx * core::kNumFeatures];
          int n = 0;
          for (int dv = -1; dv <= 1; ++dv)
            for (int du = -1; du <= 1; ++du, ++n) {
              const int x = u + du, y = v + dv;
              float value = kDepthClamp;
              if (x >= 0 && y >= 0 && x < w && y < h) {
                const float d = depth[static_cast<size_t>(y) * w + x];
                if (d >= min_depth && d <= max_depth)
                  value = std::clamp((d - z) * inv_band, -kDepthClamp, kDepthClamp);
              }
              s[n] += value;
            }
          const size_t pix = static_cast<size_t>(v) * w + u;
          s[core::kGradientFeatures.first] += grad_mean[pix];
          s[core::kGradientFeatures.first + 1] += grad_std[pix];
          s[core::kIsolationFeatures.first] += isolated[pix];
          ++features->count[idx];
          s[core::kMeasuredDepthFeatures.first] += D;
          if (!stereo) continue;
          // The voxel's own disparity gives its matching position in the right image.
          const int ur = static_cast<int>(std::floor(uf - fb / z));
          if (u < 2 || v < 2 || u >= w - 2 || v >= h - 2 || ur < 2 || ur >= w - 2) continue;
          const size_t rpix = static_cast<size_t>(v) * w + ur;
          float ncc = 0.f;  // a flat patch carries no matching evidence
          const float sl = left_std[pix], sr = right_std[rpix];
          if (sl > 1e-3f && sr > 1e-3f) {
            float cross = 0.f;
            for (int dv = -2; dv <= 2; ++dv) {
              const float* lrow = &left[static_cast<size_t>(v + dv) * w + u];
              const float* rrow = &right[static_cast<size_t>(v + dv) * w + ur];
              for (int du = -2; du <= 2; ++du) cross += lrow[du] * rrow[du];
            }
            ncc = std::clamp((cross / 25.f - left_mean[pix] * right_mean[rpix]) / (sl * sr), -1.f, 1.f);
          }
          s[core::kNccFeatures.first] += ncc;
          s[core::kNccFeatures.first + 1] += ncc * ncc;
          ++features->ncc_count[idx];
        }
      }
  };
  const int64_t num_blocks = culler.numBlocks();
#pragma omp parallel for schedule(dynamic, 8)
  for (int64_t b = 0; b < num_blocks; ++b) culler.visitBlock(b, visit);
}

}  // namespace semfuse::fusion
