// Generated datasets on disk and the paper's protocol: the visible ground truth is what a dense
// perfect trajectory observes, and results are scored against it beside the full one.
#include "pipeline/simulate_job.h"

#include "common/test_data.h"
#include "io/dataset_reader.h"
#include "io/splits.h"
#include "pipeline/evaluate_job.h"
#include "pipeline/fuse_job.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace semfuse::pipeline {
namespace {

namespace fs = std::filesystem;

sim::SimulationOptions smallRoom() {
  sim::SimulationOptions o;
  o.seed = 11;
  o.frames = 30;
  o.width = 96;
  o.height = 72;
  o.voxel_size_m = 0.1;
  o.sensors = {"perfect"};
  return o;
}

TEST(VisibleVoxels, HoldEverythingASparserPerfectTrajectoryObserves) {
  const sim::SimulationOptions o = smallRoom();
  sim::SimulatedScene s = sim::simulateScene(o, sim::sensorSpecs(o), 0);
  const std::vector<uint8_t> visible = visibleVoxels(s, o.width, o.height);
  const core::LabelVolume& gt = *s.dataset.ground_truth;
  ASSERT_EQ(visible.size(), gt.labels.size());

  // The same perfect sensor fused from every 5th pose sees a subset of what all poses see.
  fusion::DatasetFusionOptions f;
  f.grid = gt.grid;
  f.frame_step = 5;
  const fusion::DatasetFusion sparse = fusion::fuseDataset(s.dataset, f);
  int64_t seen = 0, visible_occupied = 0, occupied = 0;
  for (size_t v = 0; v < visible.size(); ++v) {
    if (sparse.fuser->semantic(0).count[v] > 0) {
      ASSERT_EQ(visible[v], 1) << "voxel " << v;
      ++seen;
    }
    if (gt.labels[v] < s.dataset.labels.freeLabel()) ++occupied, visible_occupied += visible[v];
  }
  EXPECT_GT(seen, 1000);
  // Walls are seen, their 15 cm shells and the furniture interiors mostly not.
  const double fraction = double(visible_occupied) / double(occupied);
  std::printf("visible: %.3f of the ground-truth occupied voxels\n", fraction);
  EXPECT_GT(fraction, 0.1);
  EXPECT_LT(fraction, 0.9);
}

TEST(SimulateToDirectory, WritesTheVisibilityMaskAndResultsAreScoredAgainstIt) {
  test::TempDir dir;
  const std::string out = (dir.path() / "sim").string();
  fs::create_directories(out);
  sim::SimulationOptions o = smallRoom();
  o.scenes = 2;
  const SimulateReport r = simulateToDirectory(o, out, false);
  EXPECT_EQ(r.scenes, 2);
  const core::SceneSplits splits = io::readSplits(out);
  EXPECT_EQ(splits.train.size() + splits.val.size() + splits.test.size(), 2u);
  const core::Dataset ds = io::openDataset(out + "/scene_0000");
  ASSERT_FALSE(ds.ground_truth_visible.empty());
  const auto visible_gt = ds.visibleGroundTruth();
  ASSERT_TRUE(visible_gt.has_value());

  // Perfect depth fused from every 10th frame: against the visible ground truth it scores far
  // higher than against the full one, whose unseen interiors no fusion can know.
  const std::string result = (dir.path() / "fused").string();
  fs::create_directories(result);
  fusion::DatasetFusionOptions f;
  f.voxel_size_m = 0.1;
  f.frame_step = 10;
  fuseToDirectory(ds, f, {"test", "auto"}, result);
  const Evaluation e = evaluateResult(result, ds);
  ASSERT_TRUE(e.visible.has_value());
  std::printf("perfect, every 10th frame: SA %.3f, SA_visible %.3f, FA_visible %.3f\n",
              e.volumes.semantic_accuracy, e.visible->semantic_accuracy, e.visible->free_accuracy);
  EXPECT_GT(e.visible->semantic_accuracy, e.volumes.semantic_accuracy + 0.1);
  EXPECT_LT(e.visible->gt_occupied, e.volumes.gt_occupied);
  for (const char* key : {"sa_visible", "fa_visible", "tp_visible", "dist_visible_vox"})
    EXPECT_TRUE(e.json.contains(key)) << key;
}

}  // namespace
}  // namespace semfuse::pipeline
