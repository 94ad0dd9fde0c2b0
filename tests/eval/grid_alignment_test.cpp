#include "eval/grid_alignment.h"

#include <gtest/gtest.h>

namespace semfuse::eval {
namespace {

TEST(ResampleToGrid, ShiftsByWholeVoxelsAndFillsOutside) {
  core::Grid from;
  from.dims = {3, 2, 1};
  from.voxel_size_m = 0.5;
  core::Grid to = from;
  to.dims = {4, 2, 1};
  to.origin_m.x() = 0.5 + 1e-7;  // one voxel to the right (rounded)
  const std::vector<uint8_t> v = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(resampleToGrid(v, from, to, uint8_t{9}), (std::vector<uint8_t>{2, 3, 9, 9, 5, 6, 9, 9}));
  EXPECT_THROW(resampleToGrid(std::vector<uint8_t>{1, 2}, from, to, uint8_t{0}), std::invalid_argument);
}

// Another voxel size (a 5 cm prediction scored on a 2 cm ground truth): each target voxel takes
// the source voxel nearest to its centre.
TEST(ResampleToGrid, AcrossVoxelSizesTakesTheVoxelNearestToEachCentre) {
  core::Grid from;
  from.dims = {3, 2, 1};
  from.voxel_size_m = 0.5;
  core::Grid to;
  to.dims = {6, 4, 1};
  to.voxel_size_m = 0.25;
  to.origin_m = {0.1, 0.1, 0};  // centres 0.1, 0.35, 0.6, 0.85, 1.1, 1.35 → source 0, 1, 1, 2, 2, out
  const std::vector<uint8_t> v = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(resampleToGrid(v, from, to, uint8_t{9}),
            (std::vector<uint8_t>{1, 2, 2, 3, 3, 9,  //
                                  4, 5, 5, 6, 6, 9,  //
                                  4, 5, 5, 6, 6, 9,  //
                                  9, 9, 9, 9, 9, 9}));
}

TEST(Occupancy, ClassesAreZeroFreeAndUnknownOne) {
  core::LabelVolume v;
  v.grid.dims = {4, 1, 1};
  v.labels = {0, 2, 3, core::kUnknownLabel};
  EXPECT_EQ(occupancy(v, 3).labels, (std::vector<uint8_t>{0, 0, 1, 1}));
}

}  // namespace
}  // namespace semfuse::eval
