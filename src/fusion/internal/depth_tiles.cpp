#include "fusion/internal/depth_tiles.h"

#include "fusion/internal/lane_bits.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

namespace semfuse::fusion::internal {

DepthTiles::DepthTiles(const core::DepthImage& depth, float min_m, float max_m) {
  const int w = depth.width(), h = depth.height();
  Level base;
  base.tiles_x = (w + kTile - 1) / kTile;
  base.tiles_y = (h + kTile - 1) / kTile;
  base.min.assign(static_cast<size_t>(base.tiles_x) * base.tiles_y,
                  std::numeric_limits<float>::infinity());
  base.max.assign(base.min.size(), 0.f);
  // Per band of kTile rows: the column-wise min / max (vectorised
  // across the row), then the minimum of each tile's kTile columns. This runs once per frame
  // on the integration's serial path; a per-pixel update of the tile was its largest cost.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> col_min(static_cast<size_t>(w)), col_max(static_cast<size_t>(w));
  const size_t num_pixels = static_cast<size_t>(w) * h;
  std::vector<uint8_t> valid_bytes((num_pixels + 31) / 32 * 32, 0);
  for (int ty = 0; ty < base.tiles_y; ++ty) {
    std::fill(col_min.begin(), col_min.end(), kInf);
    std::fill(col_max.begin(), col_max.end(), 0.f);
    float* cmin = col_min.data();
    float* cmax = col_max.data();
    for (int v = ty * kTile; v < std::min(h, (ty + 1) * kTile); ++v) {
      const float* row = depth.row(v);
      uint8_t* vb = valid_bytes.data() + static_cast<size_t>(v) * w;
#pragma omp simd
      for (int u = 0; u < w; ++u) {
        const float d = row[u];
        // `&`, not `&&`, and values rather than std::min's references: both stop the vectoriser.
        const bool valid = (d >= min_m) & (d <= max_m);  // false for NaN
        vb[u] = valid;
        const float lo = valid ? d : kInf, hi = valid ? d : 0.f;
        cmin[u] = lo < cmin[u] ? lo : cmin[u];
        cmax[u] = hi > cmax[u] ? hi : cmax[u];
      }
    }
    const size_t at = static_cast<size_t>(ty) * base.tiles_x;
    for (int tx = 0; tx < base.tiles_x; ++tx) {
      float mn = kInf, mx = 0.f;
      for (int u = tx * kTile; u < std::min(w, (tx + 1) * kTile); ++u) {
        mn = std::min(mn, cmin[u]);
        mx = std::max(mx, cmax[u]);
      }
      base.min[at + tx] = mn;
      base.max[at + tx] = mx;
    }
  }
  levels_.push_back(std::move(base));
  // The validity bytes packed eight to a byte, which little-endian words read as bit p % 32 of
  // word p / 32.
  valid_bits_.assign(valid_bytes.size() / 32, 0);
  uint8_t* bits = reinterpret_cast<uint8_t*>(valid_bits_.data());
  for (size_t q = 0; q < valid_bytes.size() / 8; ++q) {
    uint64_t bytes;
    std::memcpy(&bytes, valid_bytes.data() + 8 * q, sizeof bytes);
    bits[q] = packFlags(bytes);
  }
  // Each coarser level merges 2×2 tiles of the one below, until one tile covers the image.
  while (levels_.back().tiles_x > 1 || levels_.back().tiles_y > 1) {
    const Level& f = levels_.back();
    Level c;
    c.tiles_x = (f.tiles_x + 1) / 2;
    c.tiles_y = (f.tiles_y + 1) / 2;
    c.min.assign(static_cast<size_t>(c.tiles_x) * c.tiles_y, std::numeric_limits<float>::infinity());
    c.max.assign(c.min.size(), 0.f);
    for (int ty = 0; ty < f.tiles_y; ++ty)
      for (int tx = 0; tx < f.tiles_x; ++tx) {
        const size_t src = static_cast<size_t>(ty) * f.tiles_x + tx;
        const size_t dst = static_cast<size_t>(ty / 2) * c.tiles_x + tx / 2;
        c.min[dst] = std::min(c.min[dst], f.min[src]);
        c.max[dst] = std::max(c.max[dst], f.max[src]);
      }
    levels_.push_back(std::move(c));
  }
}

}  // namespace semfuse::fusion::internal
