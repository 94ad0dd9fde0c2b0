// nn::Trainer on scenes handed to it in memory (the seam to fusion is TrainingScenes): the
// schedule, validation through the injected scorer, and the checks on the scenes it is given.
// Training on fused generated scenes is tested end to end in tests/pipeline/training_test.cpp.
#include "nn/trainer.h"

#include "common/test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace semfuse::nn {
namespace {

/// A 12³ scene of two classes: a floor slab (class 0) under free space, observed by one sensor
/// whose data term says so, with a few flipped voxels.
core::SceneVolumes slabScene(uint32_t seed) {
  core::SceneVolumes s;
  s.grid.dims = {12, 12, 12};
  s.grid.voxel_size_m = 0.1;
  s.labels.classes = {"floor", "table"};
  const int K = s.labels.numLabels();
  const size_t n = static_cast<size_t>(s.grid.numVoxels());
  core::SensorVolumes v;
  v.name = "kinect";
  v.data_term.assign(n * K, 0.f);
  v.count.assign(n, 3.f);
  s.ground_truth = core::LabelVolume(s.grid);
  std::mt19937 rng(seed);
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 12; ++i) {
        const int64_t idx = s.grid.index(i, j, k);
        const int label = k < 3 ? 0 : s.labels.freeLabel();
        s.ground_truth->labels[idx] = static_cast<uint8_t>(label);
        const int evidence = rng() % 10 == 0 ? (label == 0 ? 1 : 0) : label;  // 10 % wrong
        v.data_term[idx * K + evidence] = -1.f;
      }
  s.sensors.push_back(std::move(v));
  return s;
}

TrainingOptions smallRun(int epochs) {
  TrainingOptions o;
  o.data_dir = "in-memory";
  o.sensors = {"kinect"};
  o.levels = 2;
  o.iterations = 4;
  o.epochs = epochs;
  o.crop = 8;
  o.batch = 2;
  o.crops_per_scene = 2;
  o.learning_rate = 1e-2;
  o.validate_every = 1;
  o.checkpoint_every = 100;
  return o;
}

TEST(Trainer, TrainsOnGivenScenesAndValidatesThroughTheInjectedScorer) {
  int validations = 0;
  TrainingSceneLoader load = [&](const TrainingOptions& o) {
    EXPECT_EQ(o.data_dir, "in-memory");
    TrainingScenes scenes;
    scenes.train_names = {"a", "b"};
    scenes.train = {slabScene(1), slabScene(2)};
    scenes.num_val = 1;
    scenes.validate = [&](const ReconstructionModel& model) {
      ++validations;
      EXPECT_EQ(model.config().labels.classes, (std::vector<std::string>{"floor", "table"}));
      return ValidationScores{0.5, 0.25, 0.125};
    };
    return scenes;
  };
  test::TempDir dir;
  Trainer t(smallRun(3), load);
  EXPECT_EQ(t.numTrainScenes(), 2u);
  EXPECT_EQ(t.numValScenes(), 1u);
  EXPECT_EQ(t.stepsPerEpoch(), 2);  // 2 scenes × 2 crops / batch 2
  t.run((dir.path() / "m.pt").string());
  ASSERT_EQ(t.log().size(), 3u);
  EXPECT_EQ(validations, 3);
  for (const auto& r : t.log()) {
    EXPECT_TRUE(std::isfinite(r.mean.loss));
    ASSERT_TRUE(r.val_sa.has_value());
    EXPECT_EQ(*r.val_sa, 0.5);
    EXPECT_EQ(*r.val_tp, 0.125);
  }
  EXPECT_EQ(t.validate()[1], 0.25);
  EXPECT_EQ(ReconstructionModel::load((dir.path() / "m.pt").string()).training()["val_scenes"], 1);
}

TEST(Trainer, RejectsScenesOfOtherClassesOrWithoutGroundTruthNamingThem) {
  auto loader = [](core::SceneVolumes second) -> TrainingSceneLoader {
    return [second](const TrainingOptions&) {
      TrainingScenes scenes;
      scenes.train_names = {"first", "second"};
      scenes.train = {slabScene(1), second};
      return scenes;
    };
  };
  core::SceneVolumes other = slabScene(2);
  other.labels.classes[1] = "chair";
  core::SceneVolumes unlabelled = slabScene(2);
  unlabelled.ground_truth.reset();
  for (const auto& [scene, needle] : {std::pair{other, "classes differ"}, std::pair{unlabelled, "no ground truth"}}) {
    try {
      Trainer t(smallRun(1), loader(scene));
      FAIL() << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("second"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(Trainer(smallRun(1), [](const TrainingOptions&) { return TrainingScenes{}; }),
               std::invalid_argument);
}

TEST(TrainingOptions, StepDecayScheduleAndJsonRoundTrip) {
  TrainingOptions o;
  o.learning_rate = 1e-3;
  EXPECT_EQ(o.learningRateAt(1), 1e-3);
  EXPECT_EQ(o.learningRateAt(500), 1e-3);  // constant by default
  o.lr_decay_every = 10;
  o.lr_decay = 0.5;
  EXPECT_DOUBLE_EQ(o.learningRateAt(1), 1e-3);
  EXPECT_DOUBLE_EQ(o.learningRateAt(10), 1e-3);
  EXPECT_DOUBLE_EQ(o.learningRateAt(11), 5e-4);
  EXPECT_DOUBLE_EQ(o.learningRateAt(21), 2.5e-4);
  const TrainingOptions back = trainingOptionsFromJson(toJson(o));
  EXPECT_EQ(back.lr_decay_every, 10);
  EXPECT_EQ(back.lr_decay, 0.5);
  nlohmann::json old = toJson(o);  // a checkpoint from before the schedule existed
  old.erase("lr_decay_every");
  old.erase("lr_decay");
  EXPECT_EQ(trainingOptionsFromJson(old).learningRateAt(100), 1e-3);
}

}  // namespace
}  // namespace semfuse::nn
