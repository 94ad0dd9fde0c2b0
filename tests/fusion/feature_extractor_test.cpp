#include "fusion/feature_extractor.h"

#include "common/synthetic.h"
#include "core/grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

namespace semfuse::fusion {
namespace {

// Camera at the origin looking along +z at a fronto-parallel wall at exactly 1 m.
struct WallSetup {
  core::PinholeIntrinsics K = test::tinyCamera();
  // Voxel centres at z = 0.61 … 1.39 in 2 cm steps.
  core::Grid grid = core::Grid::fromBounds({-0.3, -0.2, 0.6}, {0.3, 0.2, 1.4}, 0.02);
  core::Frame frame;
  WallSetup() {
    frame.depth_m = core::DepthImage(K.width, K.height, 1, 1.0f);
    frame.intensity = core::GrayImage(K.width, K.height, 1, 128);
  }
};

TEST(FeatureExtractor, TexturelessFrontoParallelWallHasExactDepthPatchAndZeroGradient) {
  WallSetup s;
  core::FeatureVolume fv(s.grid);
  FeatureExtractor().extract(s.frame, s.K, 0, &fv);
  const std::vector<float> f = fv.features();
  const double delta = 0.04;
  int checked = 0;
  for (int64_t v = 0; v < s.grid.numVoxels(); ++v) {
    if (fv.count[v] == 0) continue;
    const Eigen::Vector3i c = s.grid.coords(v);
    const double z = s.grid.voxelCenter(c.x(), c.y(), c.z()).z();
    const Eigen::Vector2d uv = s.K.project(s.grid.voxelCenter(c.x(), c.y(), c.z()));
    if (uv.x() < 1 || uv.y() < 1 || uv.x() > s.K.width - 2 || uv.y() > s.K.height - 2) continue;
    const double expected = std::clamp((1.0 - z) / delta, -3.0, 3.0);
    for (int k = 0; k < 9; ++k) ASSERT_NEAR(f[v * core::kNumFeatures + k], expected, 1e-5);
    ASSERT_EQ(f[v * core::kNumFeatures + 9], 0.f);   // no gradient on a textureless wall
    ASSERT_EQ(f[v * core::kNumFeatures + 10], 0.f);
    ASSERT_EQ(f[v * core::kNumFeatures + 11], 0.f);  // not a stereo sensor
    ASSERT_EQ(fv.ncc_count[v], 0u);
    ASSERT_EQ(f[v * core::kNumFeatures + 13], 0.f);  // a smooth wall has no isolated pixel
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  // The measured depth every observing ray met: the wall's 1 m, in front of it and behind.
  const std::vector<float> d = fv.meanDepth();
  for (int64_t v = 0; v < s.grid.numVoxels(); ++v) ASSERT_FLOAT_EQ(d[v], fv.count[v] > 0 ? 1.f : 0.f) << v;
}

TEST(FeatureExtractor, ObservesExactlyTheVoxelsTheIntegratorUpdates) {
  WallSetup s;
  s.frame.depth_m(10, 10) = 0.f;  // a hole
  core::FeatureVolume fv(s.grid);
  core::SemanticVolume sem(s.grid, 2);
  FeatureExtractor().extract(s.frame, s.K, 0, &fv);
  SemanticTsdfIntegrator().integrate(s.frame, s.K, &sem, nullptr);
  EXPECT_EQ(fv.count, sem.count);
}

// Feature 13 of every observed voxel against the isolated-pixel mask it should come from: the
// fraction of its (here: one) observations through an isolated pixel, i.e. 1 exactly on the rays
// of the isolated pixels. Voxels projecting within 1e-3 px of a pixel border are skipped, where
// float and double rounding may pick different pixels.
void expectIsolationFeature(const WallSetup& s, const core::FeatureVolume& fv,
                            const std::vector<std::pair<int, int>>& isolated) {
  const std::vector<float> f = fv.features();
  int on = 0, off = 0;
  for (int64_t v = 0; v < s.grid.numVoxels(); ++v) {
    if (fv.count[v] == 0) continue;
    const Eigen::Vector3i c = s.grid.coords(v);
    const Eigen::Vector2d uv = s.K.project(s.grid.voxelCenter(c.x(), c.y(), c.z())).array() + 0.5;
    const Eigen::Vector2d frac = uv.array() - uv.array().floor();
    if ((frac.array() < 1e-3).any() || (frac.array() > 1 - 1e-3).any()) continue;
    const std::pair<int, int> pixel{static_cast<int>(std::floor(uv.x())), static_cast<int>(std::floor(uv.y()))};
    const bool expected = std::find(isolated.begin(), isolated.end(), pixel) != isolated.end();
    ASSERT_EQ(f[v * core::kNumFeatures + 13], expected ? 1.f : 0.f) << "voxel " << v << " pixel " << pixel.first << "," << pixel.second;
    ++(expected ? on : off);
  }
  EXPECT_EQ(on > 0, !isolated.empty());
  EXPECT_GT(off, 1000);
}

TEST(FeatureExtractor, IsolationFeatureMarksExactlyTheRaysOfIsolatedPixels) {
  WallSetup s;
  s.frame.depth_m(40, 30) = 0.7f;    // an outlier: 30 % in front of all its neighbours
  s.frame.depth_m(20, 15) = 0.96f;   // 4 % off: within the 5 % tolerance, not isolated
  s.frame.depth_m(60, 40) = 0.6f;    // two adjacent outliers agree with each other: neither
  s.frame.depth_m(61, 40) = 0.61f;   //   is isolated (a small object looks the same)
  core::FeatureVolume fv(s.grid);
  FeatureExtractor().extract(s.frame, s.K, 0, &fv);
  expectIsolationFeature(s, fv, {{40, 30}});
}

TEST(FeatureExtractor, DepthEdgesAndHolesDoNotMakePixelsIsolated) {
  WallSetup s;
  // A step from 1 m to 1.3 m: every pixel beside the edge agrees with its own side.
  for (int v = 0; v < s.K.height; ++v)
    for (int u = 45; u < s.K.width; ++u) s.frame.depth_m(u, v) = 1.3f;
  // A pixel whose valid neighbours are all gone is isolated; invalid neighbours don't vote.
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du)
      if (du || dv) s.frame.depth_m(20 + du, 20 + dv) = 0.f;
  core::FeatureVolume fv(s.grid);
  FeatureExtractor().extract(s.frame, s.K, 0, &fv);
  expectIsolationFeature(s, fv, {{20, 20}});
}

TEST(FeatureExtractor, StereoPairAtTheVoxelsDisparityHasNccOne) {
  WallSetup s;
  s.grid = core::Grid::fromBounds({-0.3, -0.2, 0.59}, {0.3, 0.2, 1.41}, 0.02);  // a centre at z = 1
  // Random texture; the right image is the left shifted by the wall's disparity d = f·b/1 m.
  const double baseline = 4.0 / s.K.fx;  // d = 4 px exactly
  std::mt19937 rng(3);
  for (auto& p : s.frame.intensity.storage()) p = static_cast<uint8_t>(rng() % 256);
  s.frame.right_intensity = core::GrayImage(s.K.width, s.K.height, 1, 0);
  for (int v = 0; v < s.K.height; ++v)
    for (int u = 0; u + 4 < s.K.width; ++u) s.frame.right_intensity(u, v) = s.frame.intensity(u + 4, v);
  core::FeatureVolume fv(s.grid);
  FeatureExtractor().extract(s.frame, s.K, baseline, &fv);
  const std::vector<float> f = fv.features();
  int on_wall = 0, off_wall = 0;
  double off_sum = 0;
  for (int64_t v = 0; v < s.grid.numVoxels(); ++v) {
    if (fv.ncc_count[v] == 0) continue;
    const Eigen::Vector3i c = s.grid.coords(v);
    const double z = s.grid.voxelCenter(c.x(), c.y(), c.z()).z();
    const float ncc = f[v * core::kNumFeatures + 11];
    if (std::abs(z - 1.0) < 1e-6) {
      ASSERT_NEAR(ncc, 1.f, 1e-4) << "voxel on the wall";
      ASSERT_NEAR(f[v * core::kNumFeatures + 12], 0.f, 1e-3);  // one frame: no spread
      ++on_wall;
    } else if (std::abs(z - 1.0) > 0.3) {
      off_sum += ncc;
      ++off_wall;
    }
    EXPECT_GT(f[v * core::kNumFeatures + 9], 0.f);  // textured: gradient features non-zero
  }
  EXPECT_GT(on_wall, 100);
  ASSERT_GT(off_wall, 100);
  EXPECT_LT(off_sum / off_wall, 0.3);  // at the wrong disparity random texture decorrelates
}

TEST(FeatureExtractor, RightImageWithoutBaselineIsRejected) {
  WallSetup s;
  s.frame.right_intensity = s.frame.intensity;
  core::FeatureVolume fv(s.grid);
  EXPECT_THROW(FeatureExtractor().extract(s.frame, s.K, 0, &fv), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::fusion
