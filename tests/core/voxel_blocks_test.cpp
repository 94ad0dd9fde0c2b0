#include "core/voxel_blocks.h"

#include <gtest/gtest.h>

#include <vector>

namespace semfuse::core {
namespace {

TEST(BlockVoxelIndex, NumbersTheBlocksVoxelsTileByTileEachTileContiguous) {
  std::vector<int> seen(kBlockVoxels, 0);
  for (int z = 0; z < kBlockSide; ++z)
    for (int y = 0; y < kBlockSide; ++y)
      for (int x = 0; x < kBlockSide; ++x) {
        const int i = blockVoxelIndex(x, y, z);
        ASSERT_GE(i, 0);
        ASSERT_LT(i, kBlockVoxels);
        ++seen[size_t(i)];
        // The tile's 64 voxels occupy [64·tile, 64·tile + 64), tiles x fastest.
        const int tile = (x / 4) + 2 * (y / 4) + 4 * (z / 4);
        EXPECT_EQ(i / kBlockTileVoxels, tile) << x << " " << y << " " << z;
        // Inside the tile x fastest, then y, then z: the integration's lane order.
        EXPECT_EQ(i % kBlockTileVoxels, (x % 4) + 4 * (y % 4) + 16 * (z % 4));
      }
  for (int i = 0; i < kBlockVoxels; ++i) EXPECT_EQ(seen[size_t(i)], 1) << "index " << i;
  EXPECT_EQ(blockVoxelIndex(0, 0, 0), 0);
  EXPECT_EQ(blockVoxelIndex(4, 0, 0), 64);
  EXPECT_EQ(blockVoxelIndex(0, 4, 0), 128);
  EXPECT_EQ(blockVoxelIndex(0, 0, 4), 256);
  EXPECT_EQ(blockVoxelIndex(7, 7, 7), 511);
}

}  // namespace
}  // namespace semfuse::core
