// The depth-range pyramid behind block culling against brute force over the pixels: its ranges
// must contain every valid depth of the rectangle (culling is conservative) and, on the finest
// level, equal the tiles' exact extremes.
#include "fusion/internal/depth_tiles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace semfuse::fusion::internal {
namespace {

// Depths in [0.3, 5] m with holes (0), NaN, +inf, negative values and depths beyond the limits.
core::DepthImage noisyDepth(int w, int h, uint32_t seed) {
  core::DepthImage d(w, h, 1, 0.f);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> depth(0.3f, 5.f);
  std::uniform_int_distribution<int> kind(0, 19);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int k = kind(rng);
      d(u, v) = k == 0   ? 0.f
                : k == 1 ? std::numeric_limits<float>::quiet_NaN()
                : k == 2 ? std::numeric_limits<float>::infinity()
                : k == 3 ? -1.f
                         : depth(rng);
    }
  return d;
}

struct Range {
  float min = std::numeric_limits<float>::infinity(), max = 0;
};

Range bruteForce(const core::DepthImage& d, int u0, int v0, int u1, int v1, float lo, float hi) {
  Range r;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      const float x = d(u, v);
      if (!(x >= lo && x <= hi)) continue;
      r.min = std::min(r.min, x);
      r.max = std::max(r.max, x);
    }
  return r;
}

TEST(DepthTiles, FinestTilesHoldTheirPixelsExactExtremes) {
  // Sizes that are not multiples of the tile: partial tiles on the right and bottom.
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{37, 22}, std::pair{5, 3}}) {
    const core::DepthImage d = noisyDepth(w, h, static_cast<uint32_t>(w * h));
    const DepthTiles tiles(d, 0.5f, 4.5f);
    for (int v0 = 0; v0 < h; v0 += DepthTiles::kTile)
      for (int u0 = 0; u0 < w; u0 += DepthTiles::kTile) {
        const int u1 = std::min(w, u0 + DepthTiles::kTile) - 1, v1 = std::min(h, v0 + DepthTiles::kTile) - 1;
        const Range want = bruteForce(d, u0, v0, u1, v1, 0.5f, 4.5f);
        float mn, mx;
        const bool any = tiles.range(u0, v0, u1, v1, &mn, &mx);
        ASSERT_EQ(any, want.max > 0) << w << "x" << h << " tile at " << u0 << "," << v0;
        EXPECT_EQ(mn, want.min);
        EXPECT_EQ(mx, want.max);
      }
  }
}

TEST(DepthTiles, ValidBitsMarkExactlyThePixelsWithValidDepth) {
  // Pixel counts that are not multiples of 32: the last word is partial.
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{37, 22}, std::pair{5, 3}}) {
    const core::DepthImage d = noisyDepth(w, h, static_cast<uint32_t>(w + h));
    const DepthTiles tiles(d, 0.5f, 4.5f);
    const uint32_t* bits = tiles.validBits();
    int64_t valid = 0, wrong = 0;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const int64_t p = int64_t(v) * w + u;
        const bool expected = d(u, v) >= 0.5f && d(u, v) <= 4.5f;
        valid += expected;
        wrong += expected != bool((bits[p >> 5] >> (p & 31)) & 1u);
      }
    EXPECT_EQ(wrong, 0) << w << "x" << h;
    EXPECT_GT(valid, 0);
    EXPECT_LT(valid, int64_t(w) * h);  // the image has invalid pixels too
  }
}

TEST(DepthTiles, AnyRectanglesRangeContainsItsValidDepths) {
  const int w = 200, h = 150;
  core::DepthImage d = noisyDepth(w, h, 3);
  for (int u = 120; u < 160; ++u)  // a block of valid depth only
    for (int v = 40; v < 90; ++v) d(u, v) = 1.f + 0.01f * static_cast<float>(u - 120);
  const DepthTiles tiles(d, 0.5f, 4.5f);
  EXPECT_EQ(tiles.farthest(), bruteForce(d, 0, 0, w - 1, h - 1, 0.5f, 4.5f).max);
  std::mt19937 rng(11);
  int inside_valid_block = 0;
  for (int n = 0; n < 2000; ++n) {
    int u0 = std::uniform_int_distribution<int>(0, w - 1)(rng), u1 = std::uniform_int_distribution<int>(0, w - 1)(rng);
    int v0 = std::uniform_int_distribution<int>(0, h - 1)(rng), v1 = std::uniform_int_distribution<int>(0, h - 1)(rng);
    if (n % 2) {  // small rectangles inside the valid block
      u0 = 121 + n % 30;
      v0 = 41 + n % 40;
      u1 = u0 + n % 7;
      v1 = v0 + n % 5;
    }
    if (u0 > u1) std::swap(u0, u1);
    if (v0 > v1) std::swap(v0, v1);
    const Range want = bruteForce(d, u0, v0, u1, v1, 0.5f, 4.5f);
    float mn, mx;
    const bool any = tiles.range(u0, v0, u1, v1, &mn, &mx);
    if (want.max > 0) {
      ASSERT_TRUE(any);
      EXPECT_LE(mn, want.min);
      EXPECT_GE(mx, want.max);
      inside_valid_block += n % 2;
    }
  }
  EXPECT_GT(inside_valid_block, 100);  // the small rectangles inside the valid block were checked
}

}  // namespace
}  // namespace semfuse::fusion::internal
