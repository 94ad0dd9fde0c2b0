#include "fusion/feature_extractor.h"

#include "fusion/internal/block_culling.h"
#include "fusion/internal/tile_projection.h"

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

/// Where the features of a voxel go: a dense FeatureVolume (which counts its own observations)
/// or a voxel block (whose count the integrator keeps).
struct DenseFeatureLayout {
  const core::Grid* grid;
  float* sum;
  uint32_t* count;
  uint32_t* ncc_count;
  Eigen::Vector3d center(int i, int j, int k) const { return grid->voxelCenter(i, j, k); }
  int64_t rowStart(int i, int j, int k) const { return grid->index(i, j, k); }
};

struct BlockFeatureLayout {
  const core::VoxelLattice* lattice;
  Eigen::Vector3i first;
  float* sum;
  uint32_t* count;  // null: counted by the integrator
  uint32_t* ncc_count;
  Eigen::Vector3d center(int i, int j, int k) const { return lattice->voxelCenter({i, j, k}); }
  int64_t rowStart(int i, int j, int k) const {
    return core::blockVoxelIndex(i - first.x(), j - first.y(), k - first.z());
  }
};

/// One frame, ready for per-voxel feature accumulation: its depth, the per-pixel images the
/// features read (gradient statistics, isolation, stereo patch statistics) and its pose.
class FeatureFrame {
 public:
  FeatureFrame(const core::Frame& frame, const core::PinholeIntrinsics& K, double stereo_baseline_m,
               double voxel_size_m, const IntegratorOptions& options);

  const core::RigidTransform& cameraFromWorld() const { return T_cw_; }
  float band() const { return camera_.band; }
  float minDepth() const { return camera_.min_depth; }
  float maxDepth() const { return camera_.max_depth; }

  /// Accumulates the features of the voxels [lo, hi) (the layout's coordinates) this frame
  /// observes: the voxels the integrator updates (band or free space in front of it), found by
  /// the same projection (internal::forEachTile).
  template <typename Layout>
  void accumulate(const Layout& out, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;

 private:
  internal::ProjectionFrame camera_;
  bool stereo_;
  float inv_band_, fb_;
  core::RigidTransform T_cw_;
  std::vector<float> left_, right_, grad_mean_, grad_std_, left_mean_, left_std_, right_mean_, right_std_;
  std::vector<uint8_t> isolated_;
};

FeatureFrame::FeatureFrame(const core::Frame& frame, const core::PinholeIntrinsics& K, double stereo_baseline_m,
                           double voxel_size_m, const IntegratorOptions& options) {
  const char* fn = "FeatureExtractor::extract";
  const int w = K.width, h = K.height;
  if (frame.depth_m.width() != w || frame.depth_m.height() != h)
    throw std::invalid_argument(std::string(fn) + ": depth image size does not match the intrinsics");
  stereo_ = !frame.right_intensity.empty() && !frame.intensity.empty();
  if (stereo_ && !(stereo_baseline_m > 0))
    throw std::invalid_argument(std::string(fn) + ": frame has a right image but the stereo baseline is not positive");
  T_cw_ = frame.T_world_camera.inverse();
  camera_ = internal::projectionFrame(frame, K, T_cw_, voxel_size_m, options);
  inv_band_ = 1.f / camera_.band;
  fb_ = static_cast<float>(K.fx * stereo_baseline_m);

  // Per-frame images: gradient norm and its 3×3 statistics; 5×5 statistics of both views.
  const size_t npix = static_cast<size_t>(w) * h;
  left_.assign(npix, 0.f);
  if (!frame.intensity.empty())
    for (size_t i = 0; i < npix; ++i) left_[i] = frame.intensity.data()[i];
  std::vector<float> grad(npix, 0.f);
  if (!frame.intensity.empty()) {
    const std::vector<float>& left = left_;
#pragma omp parallel for schedule(static)
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const auto at = [&](int x, int y) { return left[static_cast<size_t>(std::clamp(y, 0, h - 1)) * w + std::clamp(x, 0, w - 1)]; };
        const float gx = 0.5f * (at(u + 1, v) - at(u - 1, v));
        const float gy = 0.5f * (at(u, v + 1) - at(u, v - 1));
        grad[static_cast<size_t>(v) * w + u] = std::sqrt(gx * gx + gy * gy);
      }
  }
  windowStats(grad, w, h, 1, &grad_mean_, &grad_std_);
  if (stereo_) {
    right_.assign(npix, 0.f);
    for (size_t i = 0; i < npix; ++i) right_[i] = frame.right_intensity.data()[i];
    windowStats(left_, w, h, 2, &left_mean_, &left_std_);
    windowStats(right_, w, h, 2, &right_mean_, &right_std_);
  }
  isolated_ = isolatedPixels(camera_.depth, w, h, camera_.min_depth, camera_.max_depth);
}

template <typename Layout>
void FeatureFrame::accumulate(const Layout& out, const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  const int w = camera_.width, h = camera_.height;
  const float* depth = camera_.depth;
  const float min_depth = camera_.min_depth, max_depth = camera_.max_depth;
  internal::forEachTile(out, camera_, lo, hi, [&](const internal::TileIndex& at, const internal::TileSamples& t) {
    for (uint64_t m = t.band | t.free; m; m &= m - 1) {
      const int lane = __builtin_ctzll(m);
      const int64_t idx = at(lane);
      const float z = t.z[lane], D = t.depth[lane], uf = t.u[lane];
      const int u = static_cast<int>(uf), v = static_cast<int>(t.v[lane]);
      float* s = &out.sum[idx * core::kNumFeatures];
      int n = 0;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du, ++n) {
          const int x = u + du, y = v + dv;
          float value = kDepthClamp;
          if (x >= 0 && y >= 0 && x < w && y < h) {
            const float d = depth[static_cast<size_t>(y) * w + x];
            if (d >= min_depth && d <= max_depth)
              value = std::clamp((d - z) * inv_band_, -kDepthClamp, kDepthClamp);
          }
          s[n] += value;
        }
      const size_t pix = static_cast<size_t>(v) * w + u;
      s[core::kGradientFeatures.first] += grad_mean_[pix];
      s[core::kGradientFeatures.first + 1] += grad_std_[pix];
      s[core::kIsolationFeatures.first] += isolated_[pix];
      s[core::kMeasuredDepthFeatures.first] += D;
      if (out.count) ++out.count[idx];
      if (!stereo_) continue;
      // The voxel's own disparity gives its matching position in the right image.
      const int ur = static_cast<int>(std::floor(uf - fb_ / z));
      if (u < 2 || v < 2 || u >= w - 2 || v >= h - 2 || ur < 2 || ur >= w - 2) continue;
      const size_t rpix = static_cast<size_t>(v) * w + ur;
      float ncc = 0.f;  // a flat patch carries no matching evidence
      const float sl = left_std_[pix], sr = right_std_[rpix];
      if (sl > 1e-3f && sr > 1e-3f) {
        float cross = 0.f;
        for (int dv = -2; dv <= 2; ++dv) {
          const float* lrow = &left_[static_cast<size_t>(v + dv) * w + u];
          const float* rrow = &right_[static_cast<size_t>(v + dv) * w + ur];
          for (int du = -2; du <= 2; ++du) cross += lrow[du] * rrow[du];
        }
        ncc = std::clamp((cross / 25.f - left_mean_[pix] * right_mean_[rpix]) / (sl * sr), -1.f, 1.f);
      }
      s[core::kNccFeatures.first] += ncc;
      s[core::kNccFeatures.first + 1] += ncc * ncc;
      ++out.ncc_count[idx];
    }
  });
}

}  // namespace

void FeatureExtractor::extract(const core::Frame& frame, const core::PinholeIntrinsics& K,
                               double stereo_baseline_m, core::FeatureVolume* features) const {
  if (!features) throw std::invalid_argument("FeatureExtractor::extract: no output volume");
  const core::Grid& grid = features->grid;
  const FeatureFrame f(frame, K, stereo_baseline_m, grid.voxel_size_m, options_);
  const internal::BlockCuller culler(grid, frame.depth_m, K, f.cameraFromWorld(), f.band(), f.minDepth(),
                                     f.maxDepth(), /*need_free=*/true);
  const DenseFeatureLayout out{&grid, features->sum.data(), features->count.data(), features->ncc_count.data()};
  const int64_t num_blocks = culler.numBlocks();
#pragma omp parallel for schedule(dynamic, 8)
  for (int64_t b = 0; b < num_blocks; ++b)
    culler.visitBlock(b, [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, internal::BlockCuller::Update) {
      f.accumulate(out, lo, hi);
    });
}

void FeatureExtractor::extract(const core::Frame& frame, const core::PinholeIntrinsics& K, double stereo_baseline_m,
                               core::BlockVolume* volume, const FrameBlocks& blocks, const VoxelBox* crop) const {
  if (!volume || !volume->hasFeatures())
    throw std::invalid_argument("FeatureExtractor::extract: no volume with features enabled");
  const core::VoxelLattice& lattice = volume->lattice();
  if (blocks.slots.empty()) return;
  if (!blocks.culler) throw std::invalid_argument("FeatureExtractor::extract: the blocks were not allocated for this frame");
  const FeatureFrame f(frame, K, stereo_baseline_m, lattice.voxel_size_m, options_);
  const int64_t n = static_cast<int64_t>(blocks.slots.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t i = 0; i < n; ++i) {
    const int32_t slot = blocks.slots[static_cast<size_t>(i)];
    core::VoxelBlock& b = volume->block(slot);
    const Eigen::Vector3i first = volume->index().coords(slot) * core::kBlockSide;
    Eigen::Vector3i lo = first, hi = (first.array() + core::kBlockSide).matrix();
    if (crop) {
      lo = lo.cwiseMax(crop->lo);
      hi = hi.cwiseMin(crop->hi);
    }
    // The block whole, as the integration updates it.
    const BlockFeatureLayout out{&lattice, first, b.features.get(), nullptr, b.ncc_count.get()};
    f.accumulate(out, lo, hi);
  }
}

}  // namespace semfuse::fusion
