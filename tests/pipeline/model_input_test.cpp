// A dataset fused into a model's input: one grid for every sensor, frameless sensors, and the
// fused-scene cache (reused without decoding a frame, recomputed when stale).
#include "pipeline/model_input.h"

#include "common/test_data.h"
#include "common/wall_dataset.h"
#include "core/feature_volume.h"
#include "fusion/dataset_fusion.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace semfuse::pipeline {
namespace {

TEST(FuseModelInput, EqualsFusingEachSensorAloneOnTheSharedGrid) {
  core::Dataset ds = test::wallDataset(2);
  test::addWallSensor(ds, "far", 3, 2.5);
  ModelInputSettings s;
  s.voxel_size_m = 0.1;
  const core::SceneVolumes scene = fuseModelInput(ds, {"far", "cam"}, s);
  ASSERT_EQ(scene.sensors.size(), 2u);
  EXPECT_EQ(scene.sensors[0].name, "far");  // the caller's order
  EXPECT_EQ(scene.sensors[1].name, "cam");
  EXPECT_FALSE(scene.ground_truth.has_value());
  for (const auto& v : scene.sensors) EXPECT_EQ(v.features.size(), size_t(scene.grid.numVoxels()) * core::kNumFeatures);

  fusion::DatasetFusionOptions o;
  o.grid = scene.grid;
  o.features = true;
  o.sensors = {"far"};
  const fusion::DatasetFusion alone = fusion::fuseDataset(ds, o);
  EXPECT_EQ(scene.sensors[0].data_term, alone.fuser->semantic(0).normalisedDataTerm());
  EXPECT_EQ(scene.sensors[0].features, alone.fuser->features(0).features());
}

TEST(FuseModelInput, GroundTruthGridIsUsedAndAttached) {
  core::Dataset ds = test::wallDataset(1);
  ds.ground_truth = core::LabelVolume(core::Grid::fromBounds({-1, -1, 0}, {1, 1, 3}, 0.1), 1);
  ModelInputSettings s;
  s.voxel_size_m = 0.1;
  s.features = false;
  const core::SceneVolumes scene = fuseModelInput(ds, {"cam"}, s);
  EXPECT_TRUE(scene.grid == ds.ground_truth->grid);
  ASSERT_TRUE(scene.ground_truth.has_value());
  EXPECT_TRUE(scene.sensors[0].features.empty());
  s.voxel_size_m = 0.2;  // another voxel size: unbounded, no ground truth
  EXPECT_FALSE(fuseModelInput(ds, {"cam"}, s).ground_truth.has_value());
}

TEST(FuseModelInput, CacheIsReusedWithoutLoadingAFrameAndRewrittenWhenStale) {
  test::TempDir dir;
  auto loads = std::make_shared<std::atomic<int>>(0);
  core::Dataset ds;
  ds.root = "synthetic";
  ds.labels.classes = {"wall"};
  test::addWallSensor(ds, "cam", 4, 2.0, loads);
  ds.bounds_m = std::make_pair(Eigen::Vector3d(-1.5, -1, 0), Eigen::Vector3d(1.5, 1, 2.5));
  ModelInputSettings s;
  s.voxel_size_m = 0.1;
  const std::string cache = (dir.path() / "cache").string();

  const core::SceneVolumes first = fuseModelInput(ds, {"cam"}, s, cache);
  EXPECT_EQ(loads->load(), 4);
  const core::SceneVolumes second = fuseModelInput(ds, {"cam"}, s, cache);
  EXPECT_EQ(loads->load(), 4);  // read from the cache
  EXPECT_EQ(second.sensors[0].data_term, first.sensors[0].data_term);
  EXPECT_EQ(second.sensors[0].count, first.sensors[0].count);
  EXPECT_EQ(second.sensors[0].features, first.sensors[0].features);

  s.band_voxels = 3;  // another band: another cache file
  fuseModelInput(ds, {"cam"}, s, cache);
  EXPECT_EQ(loads->load(), 8);
  s.band_voxels = 2;
  ds.bounds_m->second.z() = 3.5;  // another grid: the cached file is stale and recomputed
  const core::SceneVolumes moved = fuseModelInput(ds, {"cam"}, s, cache);
  EXPECT_EQ(loads->load(), 12);
  EXPECT_FALSE(moved.grid == first.grid);
  fuseModelInput(ds, {"cam"}, s, cache);
  EXPECT_EQ(loads->load(), 12);  // and rewritten for the new grid
}

TEST(FuseModelInput, FramelessSensorsAreUnobservedButNotAlone) {
  core::Dataset ds = test::wallDataset(1);
  test::addWallSensor(ds, "idle", 0);
  ModelInputSettings s;
  s.voxel_size_m = 0.1;
  const core::SceneVolumes scene = fuseModelInput(ds, {"cam", "idle"}, s);
  const auto& idle = scene.sensors[1];
  EXPECT_TRUE(std::all_of(idle.count.begin(), idle.count.end(), [](float c) { return c == 0; }));
  EXPECT_EQ(idle.features.size(), size_t(scene.grid.numVoxels()) * core::kNumFeatures);
  EXPECT_THROW(fuseModelInput(ds, {"idle"}, s), std::invalid_argument);
  EXPECT_THROW(fuseModelInput(ds, {"lidar"}, s), std::invalid_argument);
}

TEST(FuseModelInputTiles, TilesCutFromTheBlocksEqualTheDenseInput) {
  core::Dataset ds = test::wallDataset(2);
  test::addWallSensor(ds, "far", 3, 2.5);
  test::addWallSensor(ds, "idle", 0);
  ModelInputSettings s;
  s.voxel_size_m = 0.1;
  const std::unique_ptr<core::SceneTiles> tiles = fuseModelInputTiles(ds, {"far", "cam", "idle"}, s);
  ASSERT_EQ(tiles->sensors().size(), 3u);
  EXPECT_EQ(tiles->sensors()[2].name, "idle");

  // The dense reference: both sensors fused unbounded, then cut as a whole.
  fusion::DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.features = true;
  o.sensors = {"far", "cam"};
  const fusion::DatasetFusion fused = fusion::fuseDataset(ds, o);
  const core::SceneVolumes dense = fusion::sceneVolumes(*fused.fuser, ds.labels);
  ASSERT_TRUE(tiles->grid() == dense.grid);
  const core::DenseSceneTiles reference(dense);

  // A box reaching past the grid on every side of x and y, and part of z.
  const Eigen::Vector3i d = dense.grid.dims;
  const Eigen::Vector3i lo(-3, -2, d.z() / 2), hi(d.x() + 4, d.y() + 1, d.z() + 2);
  const core::SceneVolumes a = tiles->cut(lo, hi), b = reference.cut(lo, hi);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a.sensors[i].data_term, b.sensors[i].data_term) << i;
    EXPECT_EQ(a.sensors[i].count, b.sensors[i].count) << i;
    EXPECT_EQ(a.sensors[i].features, b.sensors[i].features) << i;
    EXPECT_EQ(a.sensors[i].mean_depth, b.sensors[i].mean_depth) << i;
  }
  const auto& idle = a.sensors[2].count;
  EXPECT_TRUE(std::all_of(idle.begin(), idle.end(), [](float c) { return c == 0; }));
  EXPECT_EQ(tiles->count(1), dense.sensors[1].count);

  // observedIn never misses an observed voxel, and is false far from every block.
  for (int z = -8; z < d.z(); z += 3)
    for (int x = -8; x < d.x(); x += 3) {
      const Eigen::Vector3i blo(x, 0, z), bhi(x + 3, d.y(), z + 3);
      if (reference.observedIn(blo, bhi)) {
        EXPECT_TRUE(tiles->observedIn(blo, bhi)) << x << " " << z;
      }
    }
  EXPECT_FALSE(tiles->observedIn({-40, -40, -40}, {-20, -20, -20}));
  EXPECT_TRUE(tiles->observedIn(Eigen::Vector3i::Zero(), d));
}

}  // namespace
}  // namespace semfuse::pipeline
