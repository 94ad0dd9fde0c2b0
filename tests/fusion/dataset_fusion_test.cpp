// Whole-dataset fusion: the one rule that picks a scene's grid, automatic bounds, errors on
// bad sensor selections, and the per-sensor volumes handed to the networks.
#include "fusion/dataset_fusion.h"
#include "fusion/multi_sensor_fuser.h"

#include "common/wall_dataset.h"
#include "core/error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>

namespace semfuse::fusion {
namespace {

TEST(FuseDataset, UnboundedFusionHoldsEveryObservedPointAndCutsNothingOff) {
  core::Dataset ds;
  ds.labels.classes = {"wall"};
  // 5 frames of the wall z = 2 m, the corner pixel of the first 8 m away.
  test::addWallSensor(ds, "cam", 5, 2.0, nullptr, 8.f);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  const DatasetFusion run = fuseDataset(ds, o);
  EXPECT_EQ(run.bounds_source, "observed");
  EXPECT_FALSE(run.fuser->bounded());
  const core::Grid& g = run.fuser->grid();
  // The wall's corners (80 × 60 pixels, fx = fy = 40 / tan 30°, cx = 39.5, cy = 29.5), the band
  // behind it, and the stray pixel 8 m away with its band: all inside, on whole blocks.
  const core::PinholeIntrinsics K = test::tinyCamera();
  const Eigen::Vector3d stray = K.unproject(0, 0, 8.0);
  EXPECT_LE(g.minCorner().x(), stray.x());
  EXPECT_LE(g.minCorner().y(), stray.y());
  EXPECT_GE(g.maxCorner().x(), K.unproject(79, 59, 2.0).x());
  EXPECT_GE(g.maxCorner().y(), K.unproject(79, 59, 2.0).y());
  EXPECT_GE(g.maxCorner().z(), 8.0 + 0.2);
  EXPECT_EQ(g.dims.x() % 8, 0);
  EXPECT_EQ(g.dims.z() % 8, 0);
  // The stray pixel's surface voxel was observed.
  const core::SemanticVolume& sem = run.fuser->semantic(0);
  const Eigen::Vector3i sv = g.worldToVoxel(stray).array().round().cast<int>();
  ASSERT_TRUE(g.contains(sv.x(), sv.y(), sv.z()));
  EXPECT_EQ(sem.count[g.index(sv.x(), sv.y(), sv.z())], 1u);
  // Memory follows what was observed: the blocks hold far fewer voxels than the box.
  uint64_t block_voxels = run.fuser->blocks(0).numBlocks() * core::kBlockVoxels;
  EXPECT_LT(block_voxels, static_cast<uint64_t>(g.numVoxels()) / 4);

  core::Dataset empty;
  empty.labels.classes = {"wall"};
  test::addWallSensor(empty, "cam", 2, /*wall_z_m=*/-1.0);  // the wall is behind the camera
  try {
    fuseDataset(empty, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no frame"), std::string::npos) << e.what();
  }
}

TEST(ChooseSceneGrid, GivenGridThenBoundsThenGroundTruthThenDatasetBoundsThenUnbounded) {
  core::Dataset ds = test::wallDataset(1);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  // Nothing stored with the dataset: unbounded.
  SceneGrid g = chooseSceneGrid(ds, o);
  EXPECT_EQ(g.source, "observed");
  EXPECT_FALSE(g.grid.has_value());

  ds.bounds_m = std::make_pair(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 3));
  g = chooseSceneGrid(ds, o);
  EXPECT_EQ(g.source, "dataset");
  EXPECT_TRUE(*g.grid == core::Grid::fromBounds({-1, -1, 0}, {1, 1, 3}, 0.1));

  // A ground truth at this voxel size wins over the stored bounds (training targets align)...
  ds.ground_truth = core::LabelVolume(core::Grid::fromBounds({-2, -2, 0}, {2, 2, 3}, 0.1));
  g = chooseSceneGrid(ds, o);
  EXPECT_EQ(g.source, "ground truth");
  EXPECT_TRUE(*g.grid == ds.ground_truth->grid);
  // ... but not at another voxel size.
  o.voxel_size_m = 0.05;
  EXPECT_EQ(chooseSceneGrid(ds, o).source, "dataset");

  o.bounds_m = std::make_pair(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0.5, 0.5));
  g = chooseSceneGrid(ds, o);
  EXPECT_EQ(g.source, "given");
  EXPECT_TRUE(*g.grid == core::Grid::fromBounds({0, 0, 0}, {0.5, 0.5, 0.5}, 0.05));

  core::Grid exact;
  exact.dims = {3, 4, 5};
  exact.voxel_size_m = 0.2;
  o.grid = exact;
  g = chooseSceneGrid(ds, o);
  EXPECT_EQ(g.source, "grid");
  EXPECT_TRUE(*g.grid == exact);
}

TEST(FuseDataset, NamesUnknownSensorsAndSensorsWithoutFrames) {
  core::Dataset ds = test::wallDataset(1);
  test::addWallSensor(ds, "idle", 0);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.sensors = {"lidar"};
  try {
    fuseDataset(ds, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lidar"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cam"), std::string::npos) << e.what();  // the available ones
  }
  o.sensors = {"cam", "idle"};
  try {
    fuseDataset(ds, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'idle'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no frames"), std::string::npos) << e.what();
  }
}

TEST(FuseDataset, SceneVolumesAreTheFusersMeanDataTermsCountsAndFeatures) {
  const core::Dataset ds = test::wallDataset(3);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.features = true;
  const DatasetFusion run = fuseDataset(ds, o);
  ASSERT_EQ(run.sensor_names, std::vector<std::string>{"cam"});
  EXPECT_EQ(run.bounds_source, "observed");
  EXPECT_EQ(run.fuser->framesIntegrated(0), 3);
  const core::SceneVolumes v = sceneVolumes(*run.fuser, ds.labels);
  EXPECT_TRUE(v.grid == run.fuser->grid());
  EXPECT_EQ(v.labels, ds.labels);
  EXPECT_FALSE(v.ground_truth.has_value());
  ASSERT_EQ(v.sensors.size(), 1u);
  EXPECT_EQ(v.sensors[0].name, "cam");
  EXPECT_EQ(v.sensors[0].data_term, run.fuser->semantic(0).normalisedDataTerm());
  EXPECT_EQ(v.sensors[0].features, run.fuser->features(0).features());
  const auto& count = run.fuser->semantic(0).count;
  ASSERT_EQ(v.sensors[0].count.size(), count.size());
  for (size_t i = 0; i < count.size(); ++i) ASSERT_EQ(v.sensors[0].count[i], float(count[i]));
  // Three identical views: every observed voxel was updated by all three.
  const auto observed = v.observed();
  EXPECT_GT(std::count(observed.begin(), observed.end(), 1), 100);
  for (size_t i = 0; i < count.size(); ++i) ASSERT_TRUE(count[i] == 0 || count[i] == 3);
  EXPECT_NO_THROW(v.validate());
}

// The paper's "half" rows: sensors splitting the trajectory fuse consecutive parts of it.
TEST(FuseDataset, SplitViewsGiveEachSensorItsPartOfTheFrames) {
  core::Dataset ds;
  ds.labels.classes = {"wall"};
  auto loads = std::make_shared<std::atomic<int>>(0);
  test::addWallSensor(ds, "a", 10, 2.0, loads);
  test::addWallSensor(ds, "b", 10, 2.0, loads);
  test::addWallSensor(ds, "c", 10, 2.0, loads);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.bounds_m = std::make_pair(Eigen::Vector3d(-1.5, -1, 0), Eigen::Vector3d(1.5, 1, 2.5));
  o.split_views = {"b", "a"};  // b the first half, a the second, c all its frames
  EXPECT_EQ(viewRange(o, "b", 10), (std::pair<size_t, size_t>{0, 5}));
  EXPECT_EQ(viewRange(o, "a", 10), (std::pair<size_t, size_t>{5, 10}));
  EXPECT_EQ(viewRange(o, "c", 10), (std::pair<size_t, size_t>{0, 10}));
  o.frame_step = 2;  // then every 2nd of the part: a 5, 7, 9 and b 0, 2, 4
  const DatasetFusion run = fuseDataset(ds, o);
  EXPECT_EQ(run.fuser->framesIntegrated(0), 3);
  EXPECT_EQ(run.fuser->framesIntegrated(1), 3);
  EXPECT_EQ(run.fuser->framesIntegrated(2), 5);
  EXPECT_EQ(loads->load(), 11);
  o.split_views = {"a", "b", "c"};  // 10 frames in thirds: 0–2, 3–5, 6–9
  EXPECT_EQ(viewRange(o, "c", 10), (std::pair<size_t, size_t>{6, 10}));
}

TEST(FuseDataset, FrameStepFusesEveryKthFrame) {
  core::Dataset ds;
  ds.labels.classes = {"wall"};
  auto loads = std::make_shared<std::atomic<int>>(0);
  test::addWallSensor(ds, "cam", 10, 2.0, loads);
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.bounds_m = std::make_pair(Eigen::Vector3d(-1.5, -1, 0), Eigen::Vector3d(1.5, 1, 2.5));
  o.frame_step = 4;  // frames 0, 4, 8
  std::vector<size_t> progress;
  const DatasetFusion run = fuseDataset(ds, o, [&](const std::string&, size_t done, size_t total) {
    EXPECT_EQ(total, 3u);
    progress.push_back(done);
  });
  EXPECT_EQ(run.fuser->framesIntegrated(0), 3);
  EXPECT_EQ(loads->load(), 3);
  EXPECT_EQ(progress, (std::vector<size_t>{1, 2, 3}));
  for (uint32_t c : run.fuser->semantic(0).count) ASSERT_TRUE(c == 0 || c == 3);
  o.frame_step = 0;
  EXPECT_THROW(fuseDataset(ds, o), std::invalid_argument);
}

// Decoding costs more than integrating: fusion asks the readers for the intensity images only
// when it extracts the features that read them, and never for the simulator's outlier masks.
TEST(FuseDataset, AsksForTheImagesOnlyWhenExtractingFeaturesAndNeverForOutlierMasks) {
  core::Dataset ds;
  ds.labels.classes = {"wall"};
  const core::Dataset wall = test::wallDataset(4);
  struct Asked {
    std::atomic<int> loads{0}, images{0}, outlier_masks{0};
  };
  auto asked = std::make_shared<Asked>();
  const core::SensorStream& plain = wall.sensors[0];
  std::vector<double> stamps;
  std::vector<core::RigidTransform> poses;
  for (size_t i = 0; i < plain.size(); ++i) stamps.push_back(plain.timestamp(i)), poses.push_back(plain.pose(i));
  ds.sensors.emplace_back(plain.info(), stamps, poses,
                          core::SensorStream::Loader([plain, asked](size_t i, const core::FrameParts& parts) {
                            ++asked->loads;
                            asked->images += parts.images;
                            asked->outlier_masks += parts.outlier_mask;
                            core::Frame f = plain.load(i);
                            if (parts.images)
                              f.intensity = core::GrayImage(f.depth_m.width(), f.depth_m.height(), 1, 128);
                            return f;
                          }));
  DatasetFusionOptions o;
  o.voxel_size_m = 0.1;
  o.bounds_m = std::make_pair(Eigen::Vector3d(-1.5, -1, 0), Eigen::Vector3d(1.5, 1, 2.5));
  fuseDataset(ds, o);
  EXPECT_EQ(asked->loads.load(), 4);
  EXPECT_EQ(asked->images.load(), 0);
  EXPECT_EQ(asked->outlier_masks.load(), 0);

  o.features = true;
  fuseDataset(ds, o);
  EXPECT_EQ(asked->loads.load(), 8);
  EXPECT_EQ(asked->images.load(), 4);
  EXPECT_EQ(asked->outlier_masks.load(), 0);

  // Everything else (viewers, the Python module, the experiments) gets every part by default.
  ds.sensors[0].load(0);
  EXPECT_EQ(asked->images.load(), 5);
  EXPECT_EQ(asked->outlier_masks.load(), 1);
}

// A frame that cannot be loaded stops the stream with its own error, in its turn: the batches
// before it are integrated, nothing after it, and the decoding threads ahead of it are stopped
// (the call returns).
TEST(FuseDataset, AFrameThatFailsToLoadStopsTheStreamInItsTurnWithItsError) {
  const core::Dataset wall = test::wallDataset(13);
  const core::SensorStream& plain = wall.sensors[0];
  std::vector<double> stamps;
  std::vector<core::RigidTransform> poses;
  for (size_t i = 0; i < plain.size(); ++i) stamps.push_back(plain.timestamp(i)), poses.push_back(plain.pose(i));
  auto loaded = std::make_shared<std::atomic<int>>(0);
  const core::SensorStream failing(plain.info(), stamps, poses,
                                   core::SensorStream::Loader([plain, loaded](size_t i, const core::FrameParts& parts) {
                                     ++*loaded;
                                     if (i == 9) throw core::IoError("frame_000009.png", "truncated PNG");
                                     return plain.load(i, parts);
                                   }));
  const core::VoxelLattice lattice{Eigen::Vector3d(-1.5, -1, 0), 0.1};
  MultiSensorFuser fuser(lattice, 2, {"cam"});
  try {
    fuser.integrateStream(0, failing, nullptr);
    FAIL() << "the stream should have failed";
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("frame_000009.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated PNG"), std::string::npos) << e.what();
  }
  // Batches of kFrameBatch = 4: frames 0–7 integrated; 8 was loaded but its batch never ran.
  EXPECT_EQ(fuser.framesIntegrated(0), 8);
  EXPECT_LE(*loaded, 13);
  // A stream that loads gives every frame, as integrating them one by one does.
  MultiSensorFuser again(lattice, 2, {"cam"}), by_one(lattice, 2, {"cam"});
  again.integrateStream(0, plain, nullptr);
  for (size_t i = 0; i < plain.size(); ++i) by_one.integrate(0, plain.load(i), plain.info().intrinsics);
  EXPECT_EQ(again.framesIntegrated(0), 13);
  const core::Grid box = lattice.box(Eigen::Vector3i(0, 0, 0), Eigen::Vector3i(30, 20, 25));
  EXPECT_EQ(again.blocks(0).tsdf(box).tsdf, by_one.blocks(0).tsdf(box).tsdf);
  EXPECT_EQ(again.blocks(0).count(box), by_one.blocks(0).count(box));
}

}  // namespace
}  // namespace semfuse::fusion
