#pragma once
/// @file Min/max of the valid depth over square pixel tiles, for conservative block culling.

#include "core/image.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

namespace semfuse::fusion::internal {

/// A pyramid of tile maps (4, 8, 16, … px): a range query reads the finest level on which the
/// rectangle spans at most four tiles per axis, so it costs at most sixteen reads while staying
/// conservative (whole tiles cover the rectangle).
class DepthTiles {
 public:
  static constexpr int kTile = 4;  ///< finest tile size in pixels

  /// Depths outside [min_m, max_m] count as invalid.
  DepthTiles(const core::DepthImage& depth, float min_m, float max_m);

  /// Valid-depth range over the pixel rectangle [u0,u1]×[v0,v1] (inclusive, clipped by the
  /// caller). Returns false when it holds no valid depth.
  bool range(int u0, int v0, int u1, int v1, float* dmin, float* dmax) const {
    const int extent = std::max(u1 - u0, v1 - v0) + 1;
    size_t level = 0;
    while (level + 1 < levels_.size() && (kTile << level) * 3 < extent) ++level;
    const Level& l = levels_[level];
    const int size = kTile << level;
    const int tu0 = u0 / size, tu1 = u1 / size, tv0 = v0 / size, tv1 = v1 / size;
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (int tv = tv0; tv <= tv1; ++tv) {
      const float* mn = &l.min[static_cast<size_t>(tv) * l.tiles_x];
      const float* mx = &l.max[static_cast<size_t>(tv) * l.tiles_x];
      for (int tu = tu0; tu <= tu1; ++tu) {
        lo = std::min(lo, mn[tu]);
        hi = std::max(hi, mx[tu]);
      }
    }
    *dmin = lo;
    *dmax = hi;
    return hi > 0;
  }

  /// The largest valid depth of the image (0 without any).
  float farthest() const { return levels_.back().max[0]; }

  /// Which pixels hold valid depth: bit p % 32 of word p / 32 for row-major pixel p.
  const uint32_t* validBits() const { return valid_bits_.data(); }

 private:
  struct Level {
    int tiles_x = 0, tiles_y = 0;
    std::vector<float> min, max;  ///< +inf / 0 for tiles without valid depth
  };
  std::vector<Level> levels_;
  std::vector<uint32_t> valid_bits_;
};

}  // namespace semfuse::fusion::internal
