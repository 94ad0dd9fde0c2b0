// The fused TSDF surface meshed chunk by chunk from the voxel blocks against the dense surface.
#include "pipeline/fused_surface.h"

#include "common/synthetic.h"
#include "mesh/class_surfaces.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <tuple>

namespace semfuse::pipeline {
namespace {

/// The mesh's triangles as sorted position triples, rounded to 1e-5 m (chunk and dense grids
/// place the same vertex from different origins, which may differ in the last float bit).
std::vector<std::array<std::tuple<long, long, long>, 3>> triangleSet(const core::TriangleMesh& m) {
  const auto key = [&](int v) {
    const Eigen::Vector3f& p = m.vertices[static_cast<size_t>(v)];
    return std::make_tuple(std::lround(p.x() * 1e5), std::lround(p.y() * 1e5), std::lround(p.z() * 1e5));
  };
  std::vector<std::array<std::tuple<long, long, long>, 3>> out;
  for (const auto& t : m.triangles) {
    std::array<std::tuple<long, long, long>, 3> tri{key(t.x()), key(t.y()), key(t.z())};
    std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());  // keeps orientation
    out.push_back(tri);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FusedTsdfSurface, ChunkedFromTheBlocksEqualsTheDenseSurface) {
  const core::PinholeIntrinsics K = test::tinyCamera();
  core::LabelSet labels;
  labels.classes = {"box", "top"};  // K = 3
  // A bounding grid whose 64-voxel chunk faces cut through the box (x = −0.12 m, y = −0.12 m).
  const core::Grid grid = core::Grid::fromBounds({-1.4, -1.4, -0.2}, {1.4, 1.4, 0.9}, 0.02);
  fusion::MultiSensorFuser bounded(grid, labels.numLabels(), {"a", "b"});
  fusion::MultiSensorFuser unbounded(core::VoxelLattice{grid.origin_m, grid.voxel_size_m}, labels.numLabels(), {"a", "b"});
  const auto frames = test::boxViews(K, 6);
  for (size_t i = 0; i < frames.size(); ++i) {
    bounded.integrate(i % 2, frames[i], K);
    unbounded.integrate(i % 2, frames[i], K);
  }
  const core::TriangleMesh dense =
      mesh::classColouredTsdfSurface(bounded.fusedTsdf(), bounded.standardDataTerm(), labels);
  ASSERT_GT(dense.triangles.size(), 1000u);
  for (const fusion::MultiSensorFuser* fuser : {&bounded, &unbounded}) {
    EXPECT_GT(fuser->surfaceChunks(8).size(), 1u);
    const core::TriangleMesh chunked = fusedTsdfSurface(*fuser, labels);
    // Welded along the chunk faces: the same vertices, no duplicates, the same triangles.
    EXPECT_EQ(chunked.vertices.size(), dense.vertices.size());
    EXPECT_EQ(triangleSet(chunked), triangleSet(dense));
    // Colours: per vertex as dense (matched by position).
    std::map<std::tuple<long, long, long>, std::array<uint8_t, 3>> colour;
    for (size_t v = 0; v < dense.vertices.size(); ++v) {
      const Eigen::Vector3f& p = dense.vertices[v];
      colour[{std::lround(p.x() * 1e5), std::lround(p.y() * 1e5), std::lround(p.z() * 1e5)}] = dense.vertex_colors[v];
    }
    for (size_t v = 0; v < chunked.vertices.size(); ++v) {
      const Eigen::Vector3f& p = chunked.vertices[v];
      ASSERT_EQ(colour.at({std::lround(p.x() * 1e5), std::lround(p.y() * 1e5), std::lround(p.z() * 1e5)}),
                chunked.vertex_colors[v]);
    }
  }
}

}  // namespace
}  // namespace semfuse::pipeline
