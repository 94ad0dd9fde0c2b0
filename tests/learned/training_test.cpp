// End-to-end tests of training on a generated scene (dataset -> fusion -> nn::Trainer through
// learned/training_data.h): overfitting, exact resume, tiled inference of a trained model, and
// learned confidences finding the simulated outliers.
#include "learned/training_data.h"

#include "common/test_data.h"
#include "core/error.h"
#include "eval/metrics.h"
#include "fusion/dataset_fusion.h"
#include "io/dataset_reader.h"
#include "nn/reconstruction_model.h"
#include "nn/trainer.h"
#include "pipeline/fusion_weights.h"
#include "pipeline/model_input.h"
#include "pipeline/simulate_job.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <numeric>

namespace semfuse::pipeline {
namespace {

namespace fs = std::filesystem;
using nn::FeatureSelection;
using nn::Reconstruction;
using nn::ReconstructionModel;
using nn::ReconstructOptions;
using nn::SensorFusion;
using nn::Trainer;
using nn::TrainingOptions;

/// One room of `simulate --seed 5 --frames 40 --width 160 --height 120 --split 1,0,0` into
/// dir/data.
void simulateOneRoom(const fs::path& dir, std::vector<std::string> sensors, double voxel_size_m) {
  sim::SimulationOptions o;
  o.seed = 5;
  o.frames = 40;
  o.width = 160;
  o.height = 120;
  o.sensors = std::move(sensors);
  o.voxel_size_m = voxel_size_m;
  o.split = {1, 0, 0};
  fs::create_directories(dir / "data");
  simulateToDirectory(o, (dir / "data").string(), false);
}

Trainer train(const TrainingOptions& o) { return Trainer(o, trainingSceneLoader()); }

/// One small generated room (10 cm voxels) with a clean and an outlier-corrupted Kinect.
class TrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    simulateOneRoom(dir_->path(), {"kinect", "noisy-kinect"}, 0.1);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string data() { return (dir_->path() / "data").string(); }
  static std::string scene() { return data() + "/scene_0000"; }

  static TrainingOptions options(std::vector<std::string> sensors, int epochs) {
    TrainingOptions o;
    o.data_dir = data();
    o.sensors = std::move(sensors);
    o.iterations = 10;
    o.epochs = epochs;
    o.crops_per_scene = 4;
    o.learning_rate = 3e-3;
    o.seed = 11;
    o.validate_every = 0;
    return o;
  }

  static eval::VolumeMetrics evaluate(const ReconstructionModel& model, const core::SceneVolumes& volumes,
                                      const ReconstructOptions& ro = {}) {
    const Reconstruction r = model.reconstruct(volumes, ro);
    return eval::evaluateVolumes(r.labels, *volumes.ground_truth, volumes.labels);
  }

  static core::SceneVolumes fused(const std::vector<std::string>& sensors, bool features) {
    ModelInputSettings s;
    s.voxel_size_m = 0.1;
    s.features = features;
    return fuseModelInput(io::openDataset(scene()), sensors, s);
  }

  static test::TempDir* dir_;
};
test::TempDir* TrainerTest::dir_ = nullptr;

// Training on one small generated scene overfits it. The room of the fixture at 20 cm
// (20 × 25 × 14 voxels, so that one 28³ crop holds all of it, seen in a new rotation/flip every
// step): 180 steps at 3e-3 and 60 at 3e-4 reach SA 0.98 (measured; at a constant 3e-3 SA still
// swings between 0.91 and 0.98 from step to step).
TEST(TrainerOverfit, OverfitsOneSmallScene) {
  test::TempDir dir;
  simulateOneRoom(dir.path(), {"kinect"}, 0.2);
  TrainingOptions o;
  o.data_dir = (dir.path() / "data").string();
  o.sensors = {"kinect"};
  o.iterations = 10;
  o.epochs = 240;
  o.crop = 28;
  o.batch = 1;
  o.learning_rate = 3e-3;
  o.lr_decay_every = 180;
  o.seed = 0;
  o.validate_every = 0;
  o.checkpoint_every = 1000;
  Trainer trainer = train(o);
  ASSERT_EQ(trainer.stepsPerEpoch(), 1);
  trainer.run((dir.path() / "overfit.pt").string());
  ModelInputSettings settings;
  settings.voxel_size_m = 0.2;
  const core::SceneVolumes volumes =
      fuseModelInput(io::openDataset((dir.path() / "data" / "scene_0000").string()), {"kinect"}, settings);
  const eval::VolumeMetrics m =
      eval::evaluateVolumes(trainer.model().reconstruct(volumes).labels, *volumes.ground_truth, volumes.labels);
  std::printf("overfit: SA %.4f FA %.4f TP %.4f, loss %.4f -> %.4f\n", m.semantic_accuracy, m.free_accuracy,
              m.completion_tp_rate, trainer.log().front().mean.loss, trainer.log().back().mean.loss);
  EXPECT_GE(m.semantic_accuracy, 0.95);
  EXPECT_GE(m.free_accuracy, 0.95);
}

TEST_F(TrainerTest, TrainingLowersTheLossAndTiledInferenceAgreesAtTheDefaultMargin) {
  Trainer trainer = train(options({"kinect"}, 40));
  trainer.run((dir_->path() / "trained.pt").string());
  const core::SceneVolumes volumes = fused({"kinect"}, false);
  const eval::VolumeMetrics m = evaluate(trainer.model(), volumes);
  std::printf("trained: SA %.4f FA %.4f TP %.4f, loss %.4f -> %.4f\n", m.semantic_accuracy, m.free_accuracy,
              m.completion_tp_rate, trainer.log().front().mean.loss, trainer.log().back().mean.loss);
  double first = 0, last = 0;
  for (int e = 0; e < 5; ++e) first += trainer.log()[e].mean.loss, last += trainer.log()[39 - e].mean.loss;
  EXPECT_LT(last, 0.8 * first);  // mean of the last 5 epochs vs the first 5

  // Tiles of 16 voxels with the default margin label almost every voxel as untiled inference,
  // and the differences vanish as the margin grows. (How many voxels differ at a given margin is
  // a property of the trained weights: two runs of this test whose gradients differ only in
  // float rounding, the fused and the operator solver, left 0.13 % and < 0.1 % different.)
  const Reconstruction whole = trainer.model().reconstruct(volumes);
  auto agreement = [&](int margin) {
    ReconstructOptions ro;
    ro.tile_voxels = 16;
    ro.margin_voxels = margin;
    const Reconstruction tiled = trainer.model().reconstruct(volumes, ro);
    EXPECT_GT(tiled.tiles, 4);
    size_t same = 0;
    for (size_t v = 0; v < whole.labels.labels.size(); ++v) same += whole.labels.labels[v] == tiled.labels.labels[v];
    const double a = double(same) / double(whole.labels.labels.size());
    std::printf("tiled (%d tiles, margin %d): %.5f of labels identical\n", tiled.tiles, tiled.margin_voxels, a);
    return a;
  };
  const double at_default = agreement(nn::kDefaultTileMargin), at_double = agreement(2 * nn::kDefaultTileMargin);
  EXPECT_GE(at_default, 0.998);
  EXPECT_GE(at_double, 0.9998);
  EXPECT_GE(at_double, at_default);
}

// A learned two-sensor run: the confidence networks, their standardisation and every input
// tensor, observation counts included, must come out of the resume bit for bit.
TEST_F(TrainerTest, ResumeEndsWhereAnUninterruptedRunEnds) {
  TrainingOptions o = options({"kinect", "noisy-kinect"}, 3);
  o.fusion = SensorFusion::kLearned;
  o.features = FeatureSelection::parse("d,g,n,count");
  o.iterations = 3;
  o.crops_per_scene = 2;
  o.batch = 2;
  o.lr_decay_every = 2;  // the rate changes after the resume point: the schedule must survive it
  o.lr_decay = 0.5;
  const std::string full = (dir_->path() / "full.pt").string(), part = (dir_->path() / "part.pt").string();
  Trainer a = train(o);
  a.run(full);

  o.epochs = 1;
  Trainer b = train(o);
  b.run(part);  // "killed" after its first checkpoint
  Trainer c = Trainer::resume(part, 3, trainingSceneLoader());
  EXPECT_EQ(c.epochsDone(), 1);
  c.run(part);
  ASSERT_EQ(a.log().size(), 3u);
  ASSERT_EQ(c.log().size(), 3u);
  for (size_t e = 0; e < 3; ++e) EXPECT_DOUBLE_EQ(a.log()[e].mean.loss, c.log()[e].mean.loss) << "epoch " << e + 1;
  const core::SceneVolumes volumes = fused({"kinect", "noisy-kinect"}, true);
  const Reconstruction ra = ReconstructionModel::load(full).reconstruct(volumes);
  const Reconstruction rc = ReconstructionModel::load(part).reconstruct(volumes);
  for (size_t i = 0; i < ra.probabilities.size(); ++i) ASSERT_EQ(ra.probabilities[i], rc.probabilities[i]);
  EXPECT_TRUE(fs::exists(part + ".log.csv"));
  EXPECT_EQ(ReconstructionModel::load(part).training()["seed"], 11);
}

TEST_F(TrainerTest, AConfidencePriorTakesEachSensorsNoiseModelAndSurvivesResume) {
  TrainingOptions o = options({"kinect", "noisy-kinect"}, 1);
  o.fusion = SensorFusion::kLearned;
  o.features = FeatureSelection::parse("d,g");
  o.confidence_prior = true;
  o.iterations = 2;
  o.crops_per_scene = 1;
  o.batch = 2;
  const std::string path = (dir_->path() / "prior.pt").string();
  Trainer t = train(o);
  t.run(path);
  const core::Dataset ds = io::openDataset(scene());
  const std::vector<core::DepthSigmaPolynomial> expected = {depthSigmaPolynomial(ds.sensor("kinect").info()),
                                                            depthSigmaPolynomial(ds.sensor("noisy-kinect").info())};
  EXPECT_EQ(ReconstructionModel::load(path).config().depth_sigma, expected);
  Trainer resumed = Trainer::resume(path, 2, trainingSceneLoader());
  EXPECT_TRUE(resumed.options().confidence_prior);
  EXPECT_EQ(resumed.model().config().depth_sigma, expected);
  o.fusion = SensorFusion::kStandard;
  EXPECT_THROW(train(o), std::invalid_argument);  // a prior of confidences a standard model has not
}

TEST_F(TrainerTest, UnknownSensorOrMissingDataAreClearErrors) {
  try {
    Trainer t = train(options({"kinect", "lidar"}, 1));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lidar"), std::string::npos) << e.what();
  }
  TrainingOptions o = options({"kinect"}, 1);
  o.data_dir = (dir_->path() / "nothing").string();
  EXPECT_THROW(train(o), core::IoError);
}

TEST_F(TrainerTest, SensorWithoutFramesIsUnobservedAndItsConfidenceUnused) {
  core::Dataset ds = io::openDataset(scene());
  core::SensorInfo info = ds.sensor("kinect").info();
  info.name = "broken";
  ds.sensors.push_back(core::SensorStream(info, {}, {}, [](size_t) -> core::Frame {
    throw std::logic_error("a sensor without frames is never loaded");
  }));
  ModelInputSettings settings;
  settings.voxel_size_m = 0.1;
  settings.features = true;
  const core::SceneVolumes with_broken = fuseModelInput(ds, {"kinect", "broken"}, settings);
  const auto& broken = with_broken.sensors[1];
  EXPECT_TRUE(std::all_of(broken.count.begin(), broken.count.end(), [](float c) { return c == 0; }));
  EXPECT_TRUE(std::all_of(broken.data_term.begin(), broken.data_term.end(), [](float f) { return f == 0; }));

  // A learned model for (kinect, broken): the broken sensor's confidence network is never
  // evaluated (c = 0 everywhere), so even garbage features of it change nothing.
  nn::ModelConfig c;
  c.labels = with_broken.labels;
  c.fusion = SensorFusion::kLearned;
  c.sensors = {"kinect", "broken"};
  c.iterations = 3;
  const ReconstructionModel model = ReconstructionModel::create(c, 1);
  const Reconstruction r = model.reconstruct(with_broken);
  EXPECT_TRUE(std::all_of(r.confidences[1].begin(), r.confidences[1].end(), [](float x) { return x == 0; }));
  core::SceneVolumes garbage = with_broken;
  for (size_t i = 0; i < garbage.sensors[1].features.size(); ++i) garbage.sensors[1].features[i] = float(i % 7) - 3;
  EXPECT_EQ(model.reconstruct(garbage).probabilities, r.probabilities);
  // Every named sensor without frames: nothing to reconstruct from.
  EXPECT_THROW(fuseModelInput(ds, {"broken"}, settings), std::invalid_argument);
}

/// Area under the ROC curve of `score` for the positives (Mann–Whitney, ties count half).
double rocAuc(const std::vector<float>& score, const std::vector<uint8_t>& positive) {
  std::vector<size_t> order(score.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] < score[b]; });
  double rank_sum = 0, pos = 0;
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j < order.size() && score[order[j]] == score[order[i]]) ++j;
    const double mid_rank = 0.5 * (i + 1 + j);
    for (size_t k = i; k < j; ++k)
      if (positive[order[k]]) rank_sum += mid_rank, ++pos;
    i = j;
  }
  const double neg = score.size() - pos;
  return (rank_sum - pos * (pos + 1) / 2) / (pos * neg);
}

// The shipped kinect + noisy-kinect learned model's confidence ranks the noisy sensor's outlier
// voxels below the rest, where the confidence acts: on voxels the clean sensor observes too (the
// fused data term is Σ c_s f_s / Σ c_s, docs/method.md §4, so where one sensor alone observes a
// voxel its confidence cancels). An outlier voxel is one where at least half of the noisy
// sensor's observations (band or free space) came through outlier pixels, by the simulator's
// per-frame outlier masks. Measured: AUC 0.948 on this room (0.949 on a campaign test room);
// the earlier learned model without feature group o (d, g only) scores 0.513 here and fails.
TEST(ShippedLearnedModel, ConfidenceIsLowAtTheNoisySensorsOutlierVoxels) {
  test::TempDir dir;
  sim::SimulationOptions so;
  so.seed = 7;
  so.frames = 40;
  so.sensors = {"kinect", "noisy-kinect"};
  so.split = {1, 0, 0};
  fs::create_directories(dir / "data");
  simulateToDirectory(so, (dir / "data").string(), false);
  const std::string room = (dir / "data" / "scene_0000").string();
  const ReconstructionModel model = ReconstructionModel::load(std::string(SEMFUSE_MODELS_DIR) + "/kinect+noisy-kinect.learned.pt");
  ASSERT_EQ(model.config().fusion, SensorFusion::kLearned);
  ModelInputSettings s;
  s.voxel_size_m = model.config().voxel_size_m;
  s.features = true;
  const core::SceneVolumes volumes = fuseModelInput(io::openDataset(room), {"kinect", "noisy-kinect"}, s);
  const Reconstruction r = model.reconstruct(volumes);

  // The noisy sensor's frames split by the outlier masks into an outliers-only and an
  // inliers-only sensor: every observation belongs to exactly one.
  core::Dataset ds = io::openDataset(room);
  const core::SensorStream noisy = ds.sensor("noisy-kinect");  // a copy: ds.sensors grows below
  auto masked = [&](const std::string& name, bool keep_outliers) {
    core::SensorInfo info = noisy.info();
    info.name = name;
    std::vector<double> times;
    std::vector<core::RigidTransform> poses;
    for (size_t i = 0; i < noisy.size(); ++i) times.push_back(noisy.timestamp(i)), poses.push_back(noisy.pose(i));
    return core::SensorStream(info, times, poses, [noisy, keep_outliers](size_t i) {
      core::Frame f = noisy.load(i);
      for (size_t p = 0; p < f.depth_m.size(); ++p)
        if ((f.outlier_mask.data()[p] != 0) != keep_outliers) f.depth_m.data()[p] = 0.f;
      return f;
    });
  };
  ds.sensors.push_back(masked("outliers", true));
  ds.sensors.push_back(masked("inliers", false));
  fusion::DatasetFusionOptions fo;
  fo.sensors = {"outliers", "inliers"};
  fo.grid = volumes.grid;
  const fusion::DatasetFusion split = fusion::fuseDataset(ds, fo);
  const auto& n_out = split.fuser->semantic(0).count;
  const auto& n_in = split.fuser->semantic(1).count;

  const auto& count = volumes.sensors[1].count;
  const auto& clean = volumes.sensors[0].count;
  std::vector<float> score;
  std::vector<uint8_t> is_outlier;
  size_t partitioned = 0, observed = 0;
  for (size_t v = 0; v < count.size(); ++v) {
    if (count[v] == 0) continue;
    ++observed;
    partitioned += n_out[v] + n_in[v] == count[v];
    if (clean[v] == 0) continue;  // the confidence cancels here
    score.push_back(-r.confidences[1][v]);  // low confidence = predicted outlier
    is_outlier.push_back(2.f * n_out[v] >= count[v]);
  }
  EXPECT_EQ(partitioned, observed);
  const size_t positives = std::count(is_outlier.begin(), is_outlier.end(), 1);
  ASSERT_GT(positives, 100u);
  const double auc = rocAuc(score, is_outlier);
  std::printf("confidence ROC AUC %.4f over %zu co-observed voxels (%zu outlier voxels)\n", auc, score.size(), positives);
  EXPECT_GE(auc, 0.85);
}

}  // namespace
}  // namespace semfuse::pipeline
