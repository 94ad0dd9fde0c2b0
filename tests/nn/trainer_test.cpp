// nn::Trainer on scenes handed to it in memory (the seam to fusion is TrainingScenes): the
// schedule, validation through the injected scorer, and the checks on the scenes it is given.
// Training on fused generated scenes is tested end to end in tests/pipeline/training_test.cpp.
#include "nn/trainer.h"

#include "common/test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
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
    scenes.train = {TrainingScene::inMemory(slabScene(1), "a"), TrainingScene::inMemory(slabScene(2), "b")};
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

/// A 24³ scene with one 3³ block of class 0 in a corner, free elsewhere.
core::SceneVolumes cornerBlockScene() {
  core::SceneVolumes s = slabScene(3);
  s.grid.dims = {24, 24, 24};
  const int K = s.labels.numLabels();
  const size_t n = static_cast<size_t>(s.grid.numVoxels());
  s.sensors[0].data_term.assign(n * K, 0.f);
  s.sensors[0].count.assign(n, 1.f);
  s.ground_truth = core::LabelVolume(s.grid, static_cast<uint8_t>(s.labels.freeLabel()));
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) s.ground_truth->labels[s.grid.index(i, j, k)] = 0;
  for (size_t v = 0; v < n; ++v) s.sensors[0].data_term[v * K + s.ground_truth->labels[v]] = -1.f;
  return s;
}

TEST(Trainer, SurfaceCropsAlwaysHoldOccupiedVoxelsUniformOnesOftenNot) {
  auto run = [](TrainingOptions::CropSampling sampling) {
    TrainingOptions o = smallRun(2);
    o.batch = 1;
    o.crops_per_scene = 20;
    o.validate_every = 0;
    o.crop_sampling = sampling;
    Trainer t(o, [](const TrainingOptions&) {
      TrainingScenes s;
      s.train = {TrainingScene::inMemory(cornerBlockScene())};
      return s;
    });
    int without_occupied = 0, steps = 0;
    while (t.epochsDone() < 2)
      t.trainEpoch([&](const TrainingProgress& p) { ++steps, without_occupied += p.last.semantic == 0; });
    EXPECT_EQ(steps, 40);
    return without_occupied;
  };
  EXPECT_EQ(run(TrainingOptions::CropSampling::kSurface), 0);
  EXPECT_GT(run(TrainingOptions::CropSampling::kUniform), 10);  // the block fills 0.2 % of the room
}

TEST(Trainer, AccumulationWarmupCosineEmaAndTheBestCheckpointResumeExactly) {
  TrainingOptions o = smallRun(4);
  o.checkpoint_every = 2;
  o.accumulate = 2;
  o.batch = 1;
  o.warmup_steps = 2;
  o.schedule = TrainingOptions::Schedule::kCosine;
  o.min_learning_rate = 1e-4;
  o.ema_decay = 0.9;
  o.class_weighting = TrainingOptions::ClassWeighting::kInverseSqrtFrequency;
  // Validation scores peak at the second validation: the best checkpoint is that epoch's. A
  // run "killed" at its third validation (after the checkpoint of epoch 2) is resumed.
  auto loader = [](int first_validation, int killed_at) {
    return [=](const TrainingOptions&) {
      TrainingScenes s;
      s.train = {TrainingScene::inMemory(slabScene(1), "a"), TrainingScene::inMemory(slabScene(2), "b")};
      s.num_val = 1;
      s.validate = [n = std::make_shared<int>(first_validation), killed_at](const ReconstructionModel&) {
        if (*n == killed_at) throw std::runtime_error("killed");
        const double score[] = {0.3, 0.7, 0.5, 0.6};
        return ValidationScores{score[(*n)++], 0, 0};
      };
      return s;
    };
  };
  test::TempDir dir;
  const std::string full = (dir.path() / "full.pt").string(), part = (dir.path() / "part.pt").string();
  Trainer a(o, loader(0, -1));
  EXPECT_EQ(a.stepsPerEpoch(), 2);  // 2 scenes × 2 crops / (batch 1 × accumulate 2)
  a.run(full);
  ASSERT_EQ(a.log().size(), 4u);
  EXPECT_DOUBLE_EQ(a.log()[0].learning_rate, o.learningRate(1, 1, 8));  // warm-up: 2nd step
  EXPECT_DOUBLE_EQ(o.learningRate(1, 0, 8), 0.5e-2);
  EXPECT_DOUBLE_EQ(o.learningRate(1, 2, 8), 1e-2);                        // cosine starts at lr
  EXPECT_NEAR(o.learningRate(4, 8, 8), 1e-4, 1e-12);                      // and ends at min
  const ReconstructionModel best = ReconstructionModel::load(bestCheckpointPath(full));
  EXPECT_EQ(best.training()["best"]["epoch"], 2);
  EXPECT_EQ(best.training()["epochs_done"], 2);
  EXPECT_EQ(bestCheckpointPath(full), (dir.path() / "full.best.pt").string());
  EXPECT_EQ(bestCheckpointPath("model"), "model.best.pt");

  Trainer b(o, loader(0, 2));
  EXPECT_THROW(b.run(part), std::runtime_error);
  Trainer c = Trainer::resume(part, 0, loader(2, -1));
  EXPECT_EQ(c.epochsDone(), 2);
  c.run(part);
  ASSERT_EQ(c.log().size(), 4u);
  for (size_t e = 0; e < 4; ++e) EXPECT_DOUBLE_EQ(a.log()[e].mean.loss, c.log()[e].mean.loss) << e;
  const core::SceneVolumes scene = slabScene(5);
  EXPECT_EQ(ReconstructionModel::load(full).reconstruct(scene).probabilities,
            ReconstructionModel::load(part).reconstruct(scene).probabilities);
  EXPECT_EQ(ReconstructionModel::load(bestCheckpointPath(full)).reconstruct(scene).probabilities,
            ReconstructionModel::load(bestCheckpointPath(part)).reconstruct(scene).probabilities);
}

TEST(Trainer, TheBestCheckpointIsTheBestBalanceOfSaAndFaNotTheBestSa) {
  // The first validation calls everything occupied (the highest SA, FA 0.5); the third is the
  // best balance: (0.75 + 0.96) / 2 = 0.855 against 0.70 and 0.835.
  TrainingSceneLoader load = [](const TrainingOptions&) {
    TrainingScenes s;
    s.train = {TrainingScene::inMemory(slabScene(1), "a"), TrainingScene::inMemory(slabScene(2), "b")};
    s.num_val = 1;
    s.validate = [n = std::make_shared<int>(0)](const ReconstructionModel&) {
      const ValidationScores scores[] = {{0.9, 0.5, 0.9}, {0.7, 0.97, 0.6}, {0.75, 0.96, 0.7}};
      return scores[(*n)++];
    };
    return s;
  };
  test::TempDir dir;
  const std::string path = (dir.path() / "m.pt").string();
  Trainer t(smallRun(3), load);
  t.run(path);
  const nlohmann::json best = ReconstructionModel::load(bestCheckpointPath(path)).training()["best"];
  EXPECT_EQ(best["epoch"], 3);
  EXPECT_DOUBLE_EQ(best["score"].get<double>(), 0.855);
  EXPECT_DOUBLE_EQ(best["val_sa"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(best["val_fa"].get<double>(), 0.96);
  EXPECT_DOUBLE_EQ(checkpointScore({0.9, 0.5, 0.9}), 0.7);
}

TEST(Trainer, RejectsScenesOfOtherClassesOrWithoutGroundTruthNamingThem) {
  auto loader = [](core::SceneVolumes second) -> TrainingSceneLoader {
    return [second](const TrainingOptions&) {
      TrainingScenes scenes;
      scenes.train = {TrainingScene::inMemory(slabScene(1), "first"), TrainingScene::inMemory(second, "second")};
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
  o.frame_step = 10;
  o.split_views = true;
  const TrainingOptions back = trainingOptionsFromJson(toJson(o));
  EXPECT_EQ(back.lr_decay_every, 10);
  EXPECT_EQ(back.lr_decay, 0.5);
  EXPECT_EQ(back.frame_step, 10);
  EXPECT_TRUE(back.split_views);
  nlohmann::json old = toJson(o);  // a checkpoint from before the schedule existed
  old.erase("lr_decay_every");
  old.erase("lr_decay");
  EXPECT_EQ(trainingOptionsFromJson(old).learningRateAt(100), 1e-3);
}

}  // namespace
}  // namespace semfuse::nn
