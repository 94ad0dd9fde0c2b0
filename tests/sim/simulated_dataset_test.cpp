// Generated datasets as a library: sensor specs from --sensors text, the train/val/test split,
// and one room's dataset (reproducible for its seed).
#include "sim/simulated_dataset.h"

#include "sim/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace semfuse::sim {
namespace {

TEST(SensorSpecs, ParsesResolutionAndRateAndMakesNamesUnique) {
  const SensorSpec k = parseSensorSpec("kinect:640x480@15", 320, 240);
  EXPECT_EQ(k.model, "kinect");
  EXPECT_EQ(k.intrinsics.width, 640);
  EXPECT_EQ(k.intrinsics.height, 480);
  EXPECT_EQ(k.frame_rate_hz, 15);
  EXPECT_EQ(parseSensorSpec("mono", 160, 120).intrinsics.width, 160);
  for (const char* bad : {"kinect@0", "kinect@x", "kinect:12x480", "kinect:640", "lidar"})
    EXPECT_THROW(parseSensorSpec(bad, 320, 240), std::invalid_argument) << bad;

  SimulationOptions o;
  o.sensors = {"kinect", "kinect@10", "stereo-sgbm@15"};
  const std::vector<SensorSpec> specs = sensorSpecs(o);
  ASSERT_EQ(specs.size(), 3u);
  EXPECT_EQ(specs[0].name, "kinect");
  EXPECT_EQ(specs[1].name, "kinect-2");
  EXPECT_EQ(specs[0].frame_step, 1);  // 30 Hz, the fastest
  EXPECT_EQ(specs[1].frame_step, 3);  // 10 Hz
  EXPECT_EQ(specs[2].frame_step, 2);  // 15 Hz
}

TEST(SplitScenes, SeededPartitionWithTheMinimumTestAndValidationRooms) {
  SimulationOptions o;
  o.scenes = 20;
  o.seed = 7;
  const core::SceneSplits s = splitScenes(o);
  EXPECT_EQ(s.train.size(), 14u);
  EXPECT_EQ(s.val.size(), 3u);
  EXPECT_EQ(s.test.size(), 3u);
  EXPECT_EQ(s.seed, 7u);
  std::set<std::string> all(s.train.begin(), s.train.end());
  all.insert(s.val.begin(), s.val.end());
  all.insert(s.test.begin(), s.test.end());
  EXPECT_EQ(all.size(), 20u);  // a partition
  EXPECT_TRUE(std::is_sorted(s.train.begin(), s.train.end()));
  EXPECT_EQ(splitScenes(o).train, s.train);  // reproducible
  o.seed = 8;
  EXPECT_NE(splitScenes(o).train, s.train);

  o.scenes = 3;
  o.split = {1, 0, 0};  // fractions of 0 mean none, even where a minimum would apply
  EXPECT_EQ(splitScenes(o).train.size(), 3u);
  o.split = {0.9, 0.05, 0.05};  // rounding to 0, but at least one test and one validation room
  const core::SceneSplits small = splitScenes(o);
  EXPECT_EQ(small.test.size(), 1u);
  EXPECT_EQ(small.val.size(), 1u);
  EXPECT_EQ(small.train.size(), 1u);
  o.split = {0.5, 0.5, 0.2};
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(SimulateScene, DatasetOfTheRoomWithGroundTruthAndSensorsAtTheirRates) {
  SimulationOptions o;
  o.seed = 3;
  o.frames = 6;
  o.width = 64;
  o.height = 48;
  o.voxel_size_m = 0.2;
  o.sensors = {"kinect", "noisy-kinect@15"};
  const std::vector<SensorSpec> specs = sensorSpecs(o);
  const SimulatedScene a = simulateScene(o, specs, 1);
  EXPECT_EQ(a.name, "scene_0001");
  EXPECT_EQ(a.dataset.root, "generated:scene_0001");
  EXPECT_EQ(a.dataset.labels.classes, a.scene->classes);
  ASSERT_EQ(a.dataset.sensors.size(), 2u);
  EXPECT_EQ(a.dataset.sensors[0].size(), 6u);
  EXPECT_EQ(a.dataset.sensors[1].size(), 3u);  // every other pose
  EXPECT_EQ(a.trajectory.size(), 6u);
  ASSERT_TRUE(a.dataset.ground_truth.has_value());
  ASSERT_TRUE(a.dataset.bounds_m.has_value());
  EXPECT_TRUE(a.dataset.ground_truth->grid ==
              core::Grid::fromBounds(a.dataset.bounds_m->first, a.dataset.bounds_m->second, 0.2));
  // Same options, same room and frames; the outlier model records its outliers.
  const SimulatedScene b = simulateScene(o, specs, 1);
  EXPECT_EQ(b.seed, a.seed);
  EXPECT_EQ(b.dataset.ground_truth->labels, a.dataset.ground_truth->labels);
  const core::Frame fa = a.dataset.sensors[1].load(2), fb = b.dataset.sensors[1].load(2);
  EXPECT_EQ(fa.depth_m.storage(), fb.depth_m.storage());
  EXPECT_FALSE(fa.outlier_mask.empty());
  EXPECT_NE(simulateScene(o, specs, 2).seed, a.seed);
}

TEST(SimulateScene, AFloorOfRoomsIsWalkedRoomByRoom) {
  SimulationOptions o;
  o.seed = 5;
  o.frames = 8;
  o.width = 64;
  o.height = 48;
  o.voxel_size_m = 0.25;
  o.sensors = {"kinect"};
  o.floor_rows = 2;
  o.floor_cols = 3;
  const SimulatedScene f = simulateScene(o, sensorSpecs(o), 0);
  std::vector<Scene> rooms;
  const Scene floor = generateFloor(f.seed, 2, 3, {}, &rooms);
  ASSERT_EQ(rooms.size(), 6u);
  EXPECT_EQ(floor.solids.size(), [&] { size_t n = 0; for (const auto& r : rooms) n += r.solids.size(); return n; }());
  EXPECT_EQ(floor.mesh.triangles.size(), f.scene->mesh.triangles.size());  // the same floor
  // Rooms on a 6.5 m pitch (max side 6 m + 0.5 m), none reaching into another's cell, one height.
  for (size_t i = 0; i < rooms.size(); ++i) {
    const Eigen::Vector3f cell(6.5f * float(i % 3), 6.5f * float(i / 3), 0.f);
    EXPECT_GE(rooms[i].boundsMin().x(), cell.x() - 0.25f) << i;
    EXPECT_GE(rooms[i].boundsMin().y(), cell.y() - 0.25f) << i;
    EXPECT_LE(rooms[i].boundsMax().x(), cell.x() + 6.25f) << i;
    EXPECT_LE(rooms[i].boundsMax().y(), cell.y() + 6.25f) << i;
    EXPECT_FLOAT_EQ(rooms[i].height_m, floor.height_m);
  }
  EXPECT_GT(floor.boundsMax().x() - floor.boundsMin().x(), 2 * 6.5f + 2.9f);
  EXPECT_GT(floor.boundsMax().y() - floor.boundsMin().y(), 6.5f + 2.9f);
  // 8 poses per room, room after room, each segment in its room's air.
  ASSERT_EQ(f.trajectory.size(), 48u);
  EXPECT_EQ(f.dataset.sensors[0].size(), 48u);
  for (size_t k = 0; k < f.trajectory.size(); ++k)
    EXPECT_TRUE(rooms[k / 8].inAir(f.trajectory[k].translation().cast<float>())) << "pose " << k;
  // Ground truth over the whole floor.
  const core::Grid& g = f.dataset.ground_truth->grid;
  EXPECT_GT(g.maxCorner().x() - g.minCorner().x(), 2 * 6.5 + 2.9);
  o.floor_cols = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::sim
