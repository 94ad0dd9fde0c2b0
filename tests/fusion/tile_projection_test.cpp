// The two projections of a 4³ tile: projectFreeTile, which boxes in front of the band use, must
// find exactly the free-space lanes projectTile finds there (the integrator relies on it for
// updates bit for bit equal to projecting every voxel), pixel for pixel, at the image's edges,
// in partial tiles and on depth with holes and out-of-range values; and the blocks the culling
// sends that way, cut by the image's edge or not, hold no voxel the full projection puts in
// the band.
#include "fusion/internal/block_culling.h"
#include "fusion/internal/depth_tiles.h"
#include "fusion/internal/tile_projection.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <memory>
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


TEST(TileProjection, BlocksTheCullingPutsInFrontOfTheBandHoldNoBandVoxel) {
  const int w = 160, h = 120;
  core::PinholeIntrinsics K;
  K.fx = K.fy = 120;
  K.cx = 79.5;
  K.cy = 59.5;
  K.width = w;
  K.height = h;
  // A bumpy wall 2–3.5 m away with holes, so that blocks in front of it straddle depth edges.
  core::Frame frame;
  frame.depth_m = core::DepthImage(w, h, 1, 0.f);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(-1.f, 1.f);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      frame.depth_m(u, v) = (u * 7 + v * 13) % 10 == 0
                                ? 0.f
                                : 2.75f + 0.5f * std::sin(0.11f * u) * std::cos(0.07f * v) + 0.2f * unit(rng);
  IntegratorOptions options;
  options.band_voxels = 2;
  options.min_depth_m = 0.1;
  options.max_depth_m = 6;
  const auto tiles = std::make_shared<const DepthTiles>(frame.depth_m, minDepth(options), maxDepth(options));
  // 2 cm voxels around the camera, well beyond the view on every side.
  const core::Grid grid = core::Grid::fromBounds({-2.0, -1.6, -0.3}, {2.0, 1.6, 3.6}, 0.02);
  int64_t front_blocks = 0, cut_by_the_edge = 0, tiles_checked = 0;
  for (int pose = 0; pose < 3; ++pose) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.15 * unit(rng), Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized()).toRotationMatrix();
    const core::RigidTransform T_cw(R, Eigen::Vector3d(0.1 * unit(rng), 0.1 * unit(rng), 0.1 * unit(rng)));
    // The integrator's own projection of the frame and culling test.
    ProjectionFrame f = projectionFrame(frame, K, T_cw, grid.voxel_size_m, options);
    f.valid_bits = tiles->validBits();
    const BlockCuller culler(grid, tiles, K, T_cw, f.band, f.min_depth, /*need_free=*/true);
    const float vs = static_cast<float>(grid.voxel_size_m);
    for (int64_t b = 0; b < culler.numBlocks(); ++b)
      culler.visitBlock(b, [&](const Eigen::Vector3i& lo, const Eigen::Vector3i& hi, BlockCuller::Update update) {
        if (update != BlockCuller::Update::kFrontOfBand) return;
        ++front_blocks;
        bool all_inside = true;
        for (int k = lo.z(); k < hi.z(); k += 4)
          for (int j = lo.y(); j < hi.y(); j += 4)
            for (int i = lo.x(); i < hi.x(); i += 4) {
              const Eigen::Vector3i n(std::min(4, hi.x() - i), std::min(4, hi.y() - j), std::min(4, hi.z() - k));
              const Eigen::Vector3f p0 = f.R * grid.voxelCenter(i, j, k).cast<float>() + f.t;
              TileSamples full;
              FreeTile front;
              projectTile(f, p0, f.R.col(0) * vs, f.R.col(1) * vs, f.R.col(2) * vs, n, &full);
              projectFreeTile(f, p0, f.R.col(0) * vs, f.R.col(1) * vs, f.R.col(2) * vs, n, &front);
              ASSERT_EQ(full.band, 0u) << "block at " << lo.transpose() << ": a voxel in the band";
              ASSERT_EQ(front.free, full.free) << "block at " << lo.transpose();
              ++tiles_checked;
            }
        // Cut by the image's edge: a corner voxel projects outside it.
        for (int c = 0; c < 8 && all_inside; ++c) {
          const Eigen::Vector3i corner((c & 1) ? hi.x() - 1 : lo.x(), (c & 2) ? hi.y() - 1 : lo.y(),
                                       (c & 4) ? hi.z() - 1 : lo.z());
          const Eigen::Vector2d uv = K.project(T_cw * grid.voxelCenter(corner.x(), corner.y(), corner.z()));
          all_inside = uv.x() + 0.5 >= 0 && uv.y() + 0.5 >= 0 && uv.x() + 0.5 < w && uv.y() + 0.5 < h;
        }
        cut_by_the_edge += !all_inside;
      });
  }
  printf("%ld blocks in front of the band (%ld cut by the image's edge), %ld tiles\n", long(front_blocks),
         long(cut_by_the_edge), long(tiles_checked));
  EXPECT_GT(front_blocks, 2000);
  EXPECT_GT(cut_by_the_edge, 300);
}

}  // namespace
}  // namespace semfuse::fusion::internal
