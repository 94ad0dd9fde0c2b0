// Boxes cut from a dense scene: exact copies inside the grid, unobserved zeros beyond it.
#include "core/scene_tiles.h"

#include "core/feature_volume.h"

#include <gtest/gtest.h>

namespace semfuse::core {
namespace {

/// A 3×2×2 scene, K = 2, one sensor: data term (v, −v), count v + 1 at voxel v, features v.
SceneVolumes numberedScene() {
  SceneVolumes s;
  s.grid.dims = {3, 2, 2};
  s.grid.voxel_size_m = 0.1;
  s.grid.origin_m = {1, 2, 3};
  s.labels.classes = {"wall"};
  SensorVolumes v;
  v.name = "cam";
  for (int i = 0; i < 12; ++i) {
    v.data_term.insert(v.data_term.end(), {float(i), float(-i)});
    v.count.push_back(float(i + 1));
    v.features.insert(v.features.end(), kNumFeatures, float(i));
    v.mean_depth.push_back(0.5f * float(i));
  }
  s.sensors.push_back(v);
  return s;
}

TEST(DenseSceneTiles, ABoxIsCopiedInsideTheGridAndUnobservedBeyondIt) {
  const SceneVolumes scene = numberedScene();
  const DenseSceneTiles tiles(scene);
  ASSERT_EQ(tiles.sensors().size(), 1u);
  EXPECT_TRUE(tiles.sensors()[0].features);
  // x in [2, 4), y in [−1, 1), z in [1, 2): voxels (2, 0, 1) = 8 inside, the rest outside.
  const SceneVolumes box = tiles.cut({2, -1, 1}, {4, 1, 2});
  EXPECT_EQ(box.grid.dims, Eigen::Vector3i(2, 2, 1));
  EXPECT_TRUE(box.grid.origin_m.isApprox(Eigen::Vector3d(1.2, 1.9, 3.1)));
  const SensorVolumes& v = box.sensors[0];
  // Box voxel (0, 1, 0) is scene voxel (2, 0, 1).
  EXPECT_EQ(v.count, (std::vector<float>{0, 0, 9, 0}));
  EXPECT_EQ(v.data_term, (std::vector<float>{0, 0, 0, 0, 8, -8, 0, 0}));
  EXPECT_EQ(v.mean_depth, (std::vector<float>{0, 0, 4, 0}));
  EXPECT_EQ(v.features[2 * kNumFeatures + kNumFeatures - 1], 8.f);
  EXPECT_EQ(v.features[3 * kNumFeatures], 0.f);
  EXPECT_TRUE(v.weight.empty());  // absent stays absent

  EXPECT_TRUE(tiles.observedIn({2, -1, 1}, {4, 1, 2}));
  EXPECT_FALSE(tiles.observedIn({3, 0, 0}, {5, 2, 2}));  // entirely beyond x
  EXPECT_EQ(tiles.totalCount(), scene.sensors[0].count);
}

TEST(DenseSceneTiles, TheCutTransformSeesEveryCut) {
  const SceneVolumes scene = numberedScene();
  DenseSceneTiles tiles(scene);
  tiles.setCutTransform([](SceneVolumes& box) {
    for (auto& s : box.sensors) s.weight.assign(s.count.size(), 2.f);
  });
  const SceneVolumes box = tiles.cut({0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(box.sensors[0].weight, std::vector<float>{2.f});
  EXPECT_EQ(box.sensors[0].count, std::vector<float>{1.f});
}

}  // namespace
}  // namespace semfuse::core
