// Per-class surfaces of labelled volumes: one watertight, class-coloured mesh per class present.
#include "mesh/class_surfaces.h"

#include "core/palette.h"
#include "mesh/topology.h"

#include <gtest/gtest.h>

namespace semfuse::mesh {
namespace {

/// 10³ voxels of 0.1 m: a 4×4×2 block of class 0 and a 2×2×2 block of class 2 in free space.
core::LabelVolume twoBlocks() {
  core::Grid g;
  g.dims = {10, 10, 10};
  g.voxel_size_m = 0.1;
  core::LabelVolume v(g, 3);  // K = 4: classes 0, 1, 2 and free = 3
  for (int k = 1; k < 3; ++k)
    for (int j = 1; j < 5; ++j)
      for (int i = 1; i < 5; ++i) v.labels[g.index(i, j, k)] = 0;
  for (int k = 6; k < 8; ++k)
    for (int j = 6; j < 8; ++j)
      for (int i = 6; i < 8; ++i) v.labels[g.index(i, j, k)] = 2;
  return v;
}

TEST(ClassSurfaces, OneWatertightColouredMeshPerClassPresent) {
  const core::LabelSet labels{{"floor", "chair", "table"}};
  const core::LabelVolume v = twoBlocks();
  const std::vector<ClassSurface> s = labelClassSurfaces(v, labels);
  ASSERT_EQ(s.size(), 2u);  // no chair voxels: no chair mesh
  EXPECT_EQ(s[0].label, 0);
  EXPECT_EQ(s[1].label, 2);
  for (const auto& c : s) {
    EXPECT_TRUE(isWatertight(c.mesh));
    ASSERT_EQ(c.mesh.vertex_colors.size(), c.mesh.vertices.size());
    EXPECT_EQ(c.mesh.vertex_colors.front(), core::labelColor(c.label, 3));
  }
  // The p = 0.5 surfaces of one-hot probabilities enclose the same voxels.
  const size_t n = v.labels.size();
  std::vector<float> p(n * 4, 0.f);
  for (size_t i = 0; i < n; ++i) p[i * 4 + v.labels[i]] = 1.f;
  const std::vector<ClassSurface> q = probabilityClassSurfaces(p, v, labels);
  ASSERT_EQ(q.size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(q[c].label, s[c].label);
    EXPECT_TRUE(isWatertight(q[c].mesh));
    EXPECT_NEAR(signedVolume(q[c].mesh), signedVolume(s[c].mesh), 1e-9);
  }
  EXPECT_NEAR(signedVolume(q[1].mesh), 8 * 0.001, 0.3 * 8 * 0.001);  // 2³ voxels of 1 dm³, rounded corners
  EXPECT_THROW(probabilityClassSurfaces(std::vector<float>(n * 3), v, labels), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::mesh
