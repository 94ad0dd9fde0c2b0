// The two projections of a 4³ tile: projectFreeTile, which boxes in front of the band use, must
// find exactly the free-space lanes projectTile finds there (the integrator relies on it for
// updates bit for bit equal to projecting every voxel), pixel for pixel, at the image's edges,
// in partial tiles and on depth with holes and out-of-range values.
#include "fusion/internal/depth_tiles.h"
#include "fusion/internal/tile_projection.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <random>

namespace semfuse::fusion::internal {
namespace {

TEST(TileProjection, FreeTilesAreTheFreeLanesOfAFullProjectionInFrontOfTheBand) {
  const int w = 160, h = 120;
  // A far wall (4–4.5 m) with holes (0), NaN and depths beyond the limit.
  core::DepthImage depth(w, h, 1, 0.f);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> far(4.f, 4.5f);
  std::uniform_int_distribution<int> kind(0, 9);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const int k = kind(rng);
      depth(u, v) = k == 0 ? 0.f : k == 1 ? std::numeric_limits<float>::quiet_NaN() : k == 2 ? 9.f : far(rng);
    }
  const DepthTiles tiles(depth, 0.1f, 6.f);
  ProjectionFrame f;
  f.depth = depth.data();
  f.width = w;
  f.height = h;
  f.fx = f.fy = 120.f;
  f.cx = 80.f;
  f.cy = 60.f;
  f.min_depth = 0.1f;
  f.max_depth = 6.f;
  f.band = 0.08f;
  f.valid_bits = tiles.validBits();

  std::uniform_real_distribution<float> unit(-1.f, 1.f);
  int64_t tiles_checked = 0, free_lanes = 0, empty = 0, partial = 0, whole = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    // A rotated tile of 2 cm voxels 0.3–3 m in front of the camera, anywhere across the view
    // and a little beyond it (lanes outside the image), some of it cut (n < 4).
    f.R = Eigen::AngleAxisf(3.f * unit(rng), Eigen::Vector3f(unit(rng), unit(rng), unit(rng)).normalized())
              .toRotationMatrix();
    const float z = 0.3f + 1.35f * (unit(rng) + 1.f);
    const Eigen::Vector3f p0(0.9f * z * unit(rng), 0.7f * z * unit(rng), z);
    const float vs = 0.02f;
    const Eigen::Vector3i n(1 + trial % 4, 1 + (trial / 4) % 4, 4 - (trial / 16) % 4);
    TileSamples full;
    FreeTile front;
    projectTile(f, p0, f.R.col(0) * vs, f.R.col(1) * vs, f.R.col(2) * vs, n, &full);
    projectFreeTile(f, p0, f.R.col(0) * vs, f.R.col(1) * vs, f.R.col(2) * vs, n, &front);
    ASSERT_EQ(full.band, 0u) << "trial " << trial << ": the tile reaches the band";
    ASSERT_EQ(front.free, full.free) << "trial " << trial;
    ++tiles_checked;
    free_lanes += __builtin_popcountll(full.free);
    const int lanes = __builtin_popcountll(full.free);
    empty += lanes == 0;
    whole += lanes == n.x() * n.y() * n.z();
    partial += lanes > 0 && lanes < n.x() * n.y() * n.z();
  }
  EXPECT_EQ(tiles_checked, 4000);
  // Every case occurs often: tiles outside the view, tiles all free, tiles with lanes lost to
  // holes and edges; 7 in 10 pixels are valid and about half the tiles are in view.
  printf("free lanes %ld; tiles without free lanes %ld, all free %ld, partly %ld\n", long(free_lanes), long(empty),
         long(whole), long(partial));
  EXPECT_GT(free_lanes, 4000 * 4);
  EXPECT_GT(empty, 400);
  EXPECT_GT(whole, 150);
  EXPECT_GT(partial, 400);
}

}  // namespace
}  // namespace semfuse::fusion::internal
