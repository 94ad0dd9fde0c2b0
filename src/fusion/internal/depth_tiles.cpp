#include "fusion/internal/depth_tiles.h"

namespace semfuse::fusion::internal {

DepthTiles::DepthTiles(const core::DepthImage& depth, float min_m, float max_m) {
  const int w = depth.width(), h = depth.height();
  Level base;
  base.tiles_x = (w + kTile - 1) / kTile;
  base.tiles_y = (h + kTile - 1) / kTile;
  base.min.assign(static_cast<size_t>(base.tiles_x) * base.tiles_y,
                  std::numeric_limits<float>::infinity());
  base.max.assign(base.min.size(), 0.f);
  base.min_all.assign(base.min.size(), std::numeric_limits<float>::infinity());
  for (int v = 0; v < h; ++v) {
    const float* row = depth.row(v);
    float* mn = &base.min[static_cast<size_t>(v / kTile) * base.tiles_x];
    float* mx = &base.max[static_cast<size_t>(v / kTile) * base.tiles_x];
    float* ma = &base.min_all[static_cast<size_t>(v / kTile) * base.tiles_x];
    for (int u = 0; u < w; ++u) {
      const float d = row[u];
      const int t = u / kTile;
      if (!(d >= min_m && d <= max_m)) {
        ma[t] = 0.f;
        continue;
      }
      mn[t] = std::min(mn[t], d);
      mx[t] = std::max(mx[t], d);
      ma[t] = std::min(ma[t], d);
    }
  }
  levels_.push_back(std::move(base));
  // Each coarser level merges 2×2 tiles of the one below, until one tile covers the image.
  while (levels_.back().tiles_x > 1 || levels_.back().tiles_y > 1) {
    const Level& f = levels_.back();
    Level c;
    c.tiles_x = (f.tiles_x + 1) / 2;
    c.tiles_y = (f.tiles_y + 1) / 2;
    c.min.assign(static_cast<size_t>(c.tiles_x) * c.tiles_y, std::numeric_limits<float>::infinity());
    c.max.assign(c.min.size(), 0.f);
    c.min_all.assign(c.min.size(), std::numeric_limits<float>::infinity());
    for (int ty = 0; ty < f.tiles_y; ++ty)
      for (int tx = 0; tx < f.tiles_x; ++tx) {
        const size_t src = static_cast<size_t>(ty) * f.tiles_x + tx;
        const size_t dst = static_cast<size_t>(ty / 2) * c.tiles_x + tx / 2;
        c.min[dst] = std::min(c.min[dst], f.min[src]);
        c.max[dst] = std::max(c.max[dst], f.max[src]);
        c.min_all[dst] = std::min(c.min_all[dst], f.min_all[src]);
      }
    levels_.push_back(std::move(c));
  }
}

}  // namespace semfuse::fusion::internal
