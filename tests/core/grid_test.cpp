#include "core/grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace semfuse::core {
namespace {

TEST(Grid, FromBoundsCoversBoxAndCentresVoxels) {
  const Grid g = Grid::fromBounds({0, 0, 0}, {1.0, 0.5, 0.25}, 0.05);
  EXPECT_EQ(g.dims, Eigen::Vector3i(20, 10, 5));
  EXPECT_NEAR(g.origin_m.x(), 0.025, 1e-12);
  EXPECT_NEAR(g.maxCorner().x(), 1.0, 1e-12);
  EXPECT_EQ(g.numVoxels(), 1000);
}

TEST(Grid, ABoxFromCornersIsSixFiniteNumbersWithEachMinBelowItsMax) {
  const auto [lo, hi] = boxFromCorners({-1, 0, 0.5, 2, 3, 4.5});
  EXPECT_EQ(lo, Eigen::Vector3d(-1, 0, 0.5));
  EXPECT_EQ(hi, Eigen::Vector3d(2, 3, 4.5));
  EXPECT_THROW(boxFromCorners({0, 0, 0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(boxFromCorners({0, 0, 2, 1, 1, 1}), std::invalid_argument);  // zmin > zmax
  EXPECT_THROW(boxFromCorners({0, 0, 1, 1, 1, 1}), std::invalid_argument);  // empty along z
  EXPECT_THROW(boxFromCorners({0, 0, 0, std::nan(""), 1, 1}), std::invalid_argument);
}

TEST(Grid, IndexAndCoordsAreInverse) {
  const Grid g = Grid::fromBounds({-1, -1, -1}, {1, 1, 1}, 0.1);
  for (int64_t idx : {int64_t(0), int64_t(17), g.numVoxels() - 1}) {
    const Eigen::Vector3i c = g.coords(idx);
    EXPECT_EQ(g.index(c.x(), c.y(), c.z()), idx);
  }
  EXPECT_EQ(g.index(1, 0, 0), 1);
  EXPECT_EQ(g.index(0, 1, 0), g.dims.x());
}

TEST(Grid, WorldToVoxelInvertsVoxelCenter) {
  const Grid g = Grid::fromBounds({-1, 0, 2}, {1, 1, 3}, 0.02);
  const Eigen::Vector3d c = g.voxelCenter(3, 7, 11);
  EXPECT_TRUE(g.worldToVoxel(c).isApprox(Eigen::Vector3d(3, 7, 11), 1e-9));
}

TEST(Grid, RejectsNonPositiveVoxelSize) {
  EXPECT_THROW(Grid::fromBounds({0, 0, 0}, {1, 1, 1}, 0.0), std::invalid_argument);
  EXPECT_THROW(Grid::fromBounds({0, 0, 0}, {1, 1, 1}, -0.1), std::invalid_argument);
  EXPECT_THROW(Grid::fromBounds({0, 0, 0}, {0, 1, 1}, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::core
