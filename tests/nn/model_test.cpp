// Tests of the model facade: checkpoints, compatibility errors, sensor combination, the loss,
// confidences at the start, and whole-scene inference.
#include "nn/internal/model_impl.h"
#include "nn/internal/training_step.h"
#include "nn/reconstruction_model.h"

#include "common/test_data.h"
#include "core/error.h"
#include "core/feature_volume.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <fstream>
#include <random>

namespace semfuse::nn {
namespace {

const std::vector<std::string> kClasses = {"wall", "floor", "chair"};  // K = 4

ModelConfig config(SensorFusion fusion, std::vector<std::string> sensors, int iterations = 4) {
  ModelConfig c;
  c.labels.classes = kClasses;
  c.fusion = fusion;
  c.sensors = std::move(sensors);
  c.features = FeatureSelection::parse("d,g,n");
  c.levels = 2;
  c.iterations = iterations;
  return c;
}

/// A scene with a random data term and features on ~half the voxels of every sensor.
core::SceneVolumes randomScene(const std::vector<std::string>& sensors, Eigen::Vector3i dims, uint32_t seed) {
  core::SceneVolumes s;
  s.grid.dims = dims;
  s.grid.voxel_size_m = 0.05;
  s.labels.classes = kClasses;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  const size_t n = static_cast<size_t>(s.grid.numVoxels());
  for (const auto& name : sensors) {
    core::SensorVolumes v;
    v.name = name;
    v.count.assign(n, 0.f);
    v.data_term.assign(n * 4, 0.f);
    v.features.assign(n * core::kNumFeatures, 0.f);
    for (size_t i = 0; i < n; ++i) {
      if (rng() % 2) continue;
      v.count[i] = 1 + rng() % 5;
      for (int l = 0; l < 4; ++l) v.data_term[i * 4 + l] = u(rng);
      for (int f = 0; f < core::kNumFeatures; ++f) v.features[i * core::kNumFeatures + f] = 3 * u(rng);
    }
    s.sensors.push_back(std::move(v));
  }
  return s;
}

TEST(FeatureSelection, GroupsMapToTheirFeatureIndicesAndRoundTrip) {
  const FeatureSelection all = FeatureSelection::parse("o,z,d,g,n,count");
  EXPECT_EQ(all.toString(), "d,g,n,o,z,count");
  std::vector<int> expected(core::kNumFeatures);
  for (int i = 0; i < core::kNumFeatures; ++i) expected[i] = i;
  EXPECT_EQ(all.featureIndices(), expected);
  EXPECT_EQ(all.numInputs(), core::kNumFeatures + 1);
  const FeatureSelection dgo = FeatureSelection::parse("d,g,o");
  EXPECT_EQ(dgo.featureIndices(), (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 13}));
  EXPECT_EQ(FeatureSelection::parse("n,z").featureIndices(), (std::vector<int>{11, 12, 14}));
  // A checkpoint written before group o existed says "d,g,n": its inputs stay the same 13.
  const FeatureSelection old = FeatureSelection::parse("d,g,n");
  EXPECT_FALSE(old.isolation || old.measured_depth);
  EXPECT_EQ(old.numInputs(), 13);
  EXPECT_EQ(FeatureSelection::parse(old.toString()).featureIndices(), old.featureIndices());
  EXPECT_THROW(FeatureSelection::parse("d,x"), std::invalid_argument);
  EXPECT_THROW(FeatureSelection::parse(""), std::invalid_argument);
}

TEST(ReconstructionModel, CheckpointRoundTripKeepsConfigAndOutputs) {
  test::TempDir dir;
  ReconstructionModel a = ReconstructionModel::create(config(SensorFusion::kLearned, {"k", "s"}), 3);
  const core::SceneVolumes scene = randomScene({"k", "s"}, {12, 10, 8}, 1);
  const std::string path = (dir / "m.pt").string();
  a.save(path, {{"seed", 3}});
  ReconstructionModel b = ReconstructionModel::load(path);
  EXPECT_EQ(toJson(a.config()), toJson(b.config()));
  EXPECT_EQ(b.training()["seed"], 3);
  EXPECT_EQ(a.numParameters(), b.numParameters());
  const Reconstruction ra = a.reconstruct(scene), rb = b.reconstruct(scene);
  ASSERT_EQ(ra.probabilities.size(), rb.probabilities.size());
  for (size_t i = 0; i < ra.probabilities.size(); ++i) ASSERT_EQ(ra.probabilities[i], rb.probabilities[i]);
  // Nothing but the checkpoint is left in the directory (written via a temporary + rename).
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST(ReconstructionModel, BadCheckpointsAreModelErrorsNamingTheFile) {
  test::TempDir dir;
  const std::string missing = (dir / "none.pt").string();
  try {
    ReconstructionModel::load(missing);
    FAIL();
  } catch (const core::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  const std::string garbage = (dir / "garbage.pt").string();
  std::ofstream(garbage) << "not a model";
  EXPECT_THROW(ReconstructionModel::load(garbage), core::ModelError);
  // A valid torch archive that is not a semfuse model.
  const std::string other = (dir / "other.pt").string();
  torch::serialize::OutputArchive archive;
  archive.write("x", torch::ones({2}));
  archive.save_to(other);
  EXPECT_THROW(ReconstructionModel::load(other), core::ModelError);
  // Writing into a missing directory fails up front, leaving nothing behind.
  const ReconstructionModel m = ReconstructionModel::create(config(SensorFusion::kStandard, {"k"}), 0);
  EXPECT_THROW(m.save((dir / "no/such/dir/m.pt").string()), core::IoError);
}

TEST(ReconstructionModel, RejectsScenesThatDoNotMatchTheModel) {
  ReconstructionModel m = ReconstructionModel::create(config(SensorFusion::kLearned, {"k", "s"}), 0);
  core::SceneVolumes scene = randomScene({"k", "s"}, {8, 8, 8}, 2);
  EXPECT_NO_THROW(m.checkCompatible(scene, "scene"));

  core::SceneVolumes other_k = scene;
  other_k.labels.classes.push_back("sofa");
  EXPECT_THROW(m.checkCompatible(other_k, "scene"), core::ModelError);
  core::SceneVolumes renamed = scene;
  renamed.labels.classes[1] = "ceiling";
  EXPECT_THROW(m.checkCompatible(renamed, "scene"), core::ModelError);
  core::SceneVolumes missing = randomScene({"k"}, {8, 8, 8}, 2);
  try {
    m.checkCompatible(missing, "dataset 'x'");
    FAIL();
  } catch (const core::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks sensor 's'"), std::string::npos) << e.what();
  }
  core::SceneVolumes no_features = scene;
  no_features.sensors[1].features.clear();
  EXPECT_THROW(m.checkCompatible(no_features, "scene"), core::ModelError);
  EXPECT_THROW(m.useSensors({"k", "t"}), core::ModelError);
  EXPECT_NO_THROW(m.useSensors({"s", "k"}));  // same set, any order

  // A standard model averages whatever sensors it is given.
  ReconstructionModel st = ReconstructionModel::create(config(SensorFusion::kStandard, {"k"}), 0);
  EXPECT_THROW(st.checkCompatible(randomScene({"t"}, {8, 8, 8}, 3), "scene"), core::ModelError);
  st.useSensors({"t"});
  EXPECT_NO_THROW(st.checkCompatible(randomScene({"t"}, {8, 8, 8}, 3), "scene"));
}

TEST(SemanticFusionNet, StandardFusionIsTheMeanOverObservingSensors) {
  internal::SemanticFusionNet net(config(SensorFusion::kStandard, {"a", "b"}));
  internal::SensorTensors a, b;
  // Voxel 0 seen by both, voxel 1 by a only, voxel 2 by nobody.
  a.data_term = torch::tensor({1.f, -1.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  a.count = torch::tensor({2.f, 1.f, 0.f}).view({1, 1, 1, 1, 3});
  b.data_term = torch::tensor({3.f, 0.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  b.count = torch::tensor({5.f, 0.f, 0.f}).view({1, 1, 1, 1, 3});
  const torch::Tensor f = net->fuse({a, b});
  EXPECT_FLOAT_EQ(f[0][2][0][0][0].item<float>(), 2.f);
  EXPECT_FLOAT_EQ(f[0][2][0][0][1].item<float>(), -1.f);
  EXPECT_FLOAT_EQ(f[0][2][0][0][2].item<float>(), 0.f);
}

// Hand-crafted weights replace the indicator: Σ_s w_s f_s / Σ_s w_s, a voxel seen by one sensor
// keeps its data whatever its weight, and a learned model refuses them.
TEST(SemanticFusionNet, HandCraftedWeightsGiveTheWeightedAverage) {
  internal::SemanticFusionNet net(config(SensorFusion::kStandard, {"a", "b"}));
  internal::SensorTensors a, b;
  a.data_term = torch::tensor({1.f, -1.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  a.count = torch::tensor({2.f, 1.f, 0.f}).view({1, 1, 1, 1, 3});
  a.weight = torch::tensor({0.25f, 0.01f, 0.f}).view({1, 1, 1, 1, 3});
  b.data_term = torch::tensor({3.f, 0.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  b.count = torch::tensor({5.f, 0.f, 0.f}).view({1, 1, 1, 1, 3});
  b.weight = torch::tensor({0.75f, 0.f, 0.f}).view({1, 1, 1, 1, 3});
  const torch::Tensor f = net->fuse({a, b});
  EXPECT_FLOAT_EQ(f[0][2][0][0][0].item<float>(), 0.25f * 1.f + 0.75f * 3.f);
  EXPECT_FLOAT_EQ(f[0][2][0][0][1].item<float>(), -1.f);
  EXPECT_FLOAT_EQ(f[0][2][0][0][2].item<float>(), 0.f);
  internal::SemanticFusionNet learned(config(SensorFusion::kLearned, {"a", "b"}));
  a.features = b.features = torch::zeros({1, core::kNumFeatures, 1, 1, 3});
  EXPECT_THROW(learned->fuse({a, b}), std::invalid_argument);
}

/// Two sensors on three voxels (K = 4, all channels alike): a observes voxels 0 and 1 with data
/// terms 1 and −1, b only voxel 0 with 3; random features.
std::pair<internal::SensorTensors, internal::SensorTensors> threeVoxelSensors() {
  internal::SensorTensors a, b;
  a.data_term = torch::tensor({1.f, -1.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  a.count = torch::tensor({2.f, 1.f, 0.f}).view({1, 1, 1, 1, 3});
  b.data_term = torch::tensor({3.f, 0.f, 0.f}).view({1, 1, 1, 1, 3}).repeat({1, 4, 1, 1, 1});
  b.count = torch::tensor({5.f, 0.f, 0.f}).view({1, 1, 1, 1, 3});
  a.features = torch::randn({1, core::kNumFeatures, 1, 1, 3});
  b.features = torch::randn({1, core::kNumFeatures, 1, 1, 3});
  return {a, b};
}

/// Confidence networks that output the constant c[s] (last layer: weights 0, bias c[s]).
void setConstantConfidences(internal::SemanticFusionNet& net, const std::vector<float>& c) {
  torch::NoGradGuard no_grad;
  for (size_t s = 0; s < c.size(); ++s) {
    auto params = net->confidenceNet(s)->named_parameters();
    params["fc4.weight"].zero_();
    params["fc4.bias"].fill_(c[s]);
  }
}

// f = Σ_s c_s ∘ f_s / Σ_s c_s: constant confidences (last layer weights 0, bias c) give exact
// values; c ≡ 1 is the standard mean above, and a voxel seen by one sensor keeps its data.
TEST(SemanticFusionNet, LearnedFusionIsTheConfidenceWeightedAverage) {
  internal::SemanticFusionNet net(config(SensorFusion::kLearned, {"a", "b"}));
  setConstantConfidences(net, {0.5f, 2.f});
  auto [a, b] = threeVoxelSensors();
  std::vector<torch::Tensor> confidences;
  const torch::Tensor f = net->fuse({a, b}, &confidences);
  EXPECT_FLOAT_EQ(f[0][2][0][0][0].item<float>(), (0.5f * 1 + 2.f * 3) / (0.5f + 2.f));
  EXPECT_FLOAT_EQ(f[0][2][0][0][1].item<float>(), -1.f);
  EXPECT_FLOAT_EQ(f[0][2][0][0][2].item<float>(), 0.f);
  ASSERT_EQ(confidences.size(), 2u);
  EXPECT_FLOAT_EQ(confidences[1][0][0][0][0][0].item<float>(), 2.f);
  EXPECT_FLOAT_EQ(confidences[1][0][0][0][0][1].item<float>(), 0.f);  // unobserved by b
}

// With a depth-noise prior, c_s = (σ_ref / σ_s(D))² · MLP_s: an MLP of constant 1 gives exactly
// the inverse-variance weights at each voxel's mean measured depth D (feature 14).
TEST(SemanticFusionNet, ADepthNoisePriorMakesConfidencesCorrectionsOfInverseVarianceWeights) {
  ModelConfig c = config(SensorFusion::kLearned, {"a", "b"});
  c.depth_sigma = {{0.001, 0.0, 0.002}, {0.0, 0.0, 0.01}};  // σ_a = 1 mm + 2 mm·D², σ_b = 1 cm·D²
  internal::SemanticFusionNet net(c);
  setConstantConfidences(net, {1.f, 1.f});
  auto [a, b] = threeVoxelSensors();
  const int z = core::kMeasuredDepthFeatures.first;
  a.features[0][z] = torch::tensor({1.f, 2.f, 0.f}).view({1, 1, 3});
  b.features[0][z] = torch::tensor({2.f, 0.f, 0.f}).view({1, 1, 3});
  std::vector<torch::Tensor> confidences;
  const torch::Tensor f = net->fuse({a, b}, &confidences);
  const double wa1 = std::pow(0.01 / 0.003, 2), wa2 = std::pow(0.01 / 0.009, 2), wb2 = std::pow(0.01 / 0.04, 2);
  EXPECT_NEAR(confidences[0][0][0][0][0][0].item<float>(), wa1, 1e-5 * wa1);
  EXPECT_NEAR(confidences[0][0][0][0][0][1].item<float>(), wa2, 1e-5 * wa2);
  EXPECT_EQ(confidences[0][0][0][0][0][2].item<float>(), 0.f);  // unobserved
  EXPECT_NEAR(confidences[1][0][0][0][0][0].item<float>(), wb2, 1e-5 * wb2);
  EXPECT_NEAR(f[0][2][0][0][0].item<float>(), (wa1 * 1 + wb2 * 3) / (wa1 + wb2), 1e-5);
  EXPECT_FLOAT_EQ(f[0][2][0][0][1].item<float>(), -1.f);

  // Recorded with the model; only for learned fusion, one positive polynomial per sensor.
  EXPECT_EQ(modelConfigFromJson(toJson(c)).depth_sigma, c.depth_sigma);
  nlohmann::json old = toJson(config(SensorFusion::kLearned, {"a", "b"}));
  old.erase("depth_sigma");  // a checkpoint from before the prior: none
  EXPECT_TRUE(modelConfigFromJson(old).depth_sigma.empty());
  ModelConfig bad = c;
  bad.depth_sigma.pop_back();
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = c;
  bad.depth_sigma[1] = {0.0, -0.01, 0.0};
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = c;
  bad.fusion = SensorFusion::kStandard;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(ConfidenceNet, ChunkedInferenceEqualsOneBatch) {
  torch::manual_seed(2);
  internal::ConfidenceNet net(13);
  {
    torch::NoGradGuard no_grad;  // non-trivial weights, so that every ReLU and row matters
    for (auto& p : net->parameters()) p.normal_(0.0, 0.5);
  }
  const torch::Tensor x = torch::randn({50001, 13});  // several chunks and a partial one
  const torch::Tensor whole = net->forward(x).detach();  // grad mode: one batch
  torch::Tensor chunked;
  {
    torch::InferenceMode inference;
    chunked = net->forward(x);
  }
  ASSERT_EQ(chunked.sizes(), whole.sizes());
  EXPECT_GT((whole > 0).sum().item<int64_t>(), 1000);
  // Equal up to float rounding (BLAS blocks the products differently for other row counts).
  const double scale = whole.abs().max().item<double>();
  EXPECT_LT((whole - chunked).abs().max().item<double>(), 1e-6 * scale) << "outputs up to " << scale;
}

TEST(SemanticFusionNet, ConfidencesStartNearOneOnObservedVoxelsAndStayNonNegative) {
  const ModelConfig c = config(SensorFusion::kLearned, {"k", "s"});
  ReconstructionModel m = ReconstructionModel::create(c, 5);
  const core::SceneVolumes scene = randomScene({"k", "s"}, {16, 12, 8}, 4);
  const Reconstruction r = m.reconstruct(scene);
  ASSERT_EQ(r.confidences.size(), 2u);
  for (size_t s = 0; s < 2; ++s)
    for (size_t v = 0; v < r.confidences[s].size(); ++v) {
      if (scene.sensors[s].count[v] > 0) {
        ASSERT_NEAR(r.confidences[s][v], 1.0, 0.02);
      } else {
        ASSERT_EQ(r.confidences[s][v], 0.f);  // unobserved: not evaluated
      }
    }
  // With large random weights some confidences would go negative before the final ReLU.
  internal::SemanticFusionNet net(c);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : net->confidenceNet(0)->parameters()) p.normal_(0, 1);
  }
  internal::SensorTensors t;
  t.features = torch::randn({1, 13, 4, 4, 4});
  t.count = torch::ones({1, 1, 4, 4, 4});
  t.data_term = torch::zeros({1, 4, 4, 4, 4});
  const torch::Tensor conf = net->confidence(0, t);
  EXPECT_GE(conf.min().item<float>(), 0.f);
  EXPECT_GT(conf.max().item<float>(), 0.f);
}

TEST(Loss, CrossEntropySeparatelyOverOccupiedAndFreeVoxelsUnknownExcluded) {
  // K = 2 (class 0, free 1): an occupied voxel with p0 = σ(2), a free one with p1 = σ(−1),
  // and an unknown one that would dominate the loss if it were counted.
  torch::Tensor l = torch::zeros({1, 2, 1, 1, 3});
  l[0][0][0][0][0] = 2.0; l[0][1][0][0][0] = 0.0;   // occupied voxel
  l[0][0][0][0][1] = 0.0; l[0][1][0][0][1] = -1.0;  // free voxel
  l[0][0][0][0][2] = 50.0; l[0][1][0][0][2] = -50.0;  // unknown: would dominate if counted
  const torch::Tensor gt = torch::tensor({0, 1, -1}, torch::kInt64).view({1, 1, 1, 3});
  StepLosses parts;
  const double loss = internal::semanticLoss(l, gt, 1, 1.5, &parts).item<double>();
  const double ls = std::log(1 + std::exp(-2.0));  // −log σ(2)
  const double lf = std::log(1 + std::exp(1.0));   // −log σ(−1)
  EXPECT_NEAR(parts.semantic, ls, 1e-6);
  EXPECT_NEAR(parts.free, lf, 1e-6);
  EXPECT_NEAR(loss, ls + 1.5 * lf, 1e-6);
}

TEST(Loss, ClassWeightsWeighTheOccupiedTermPerVoxelClass) {
  // K = 3: two occupied voxels of classes 0 and 1 with different losses; weights 3 and 1 give
  // the weighted mean (3 a + b) / 4 instead of (a + b) / 2. Free space is unweighted.
  torch::Tensor l = torch::zeros({1, 3, 1, 1, 3});
  l[0][0][0][0][0] = 1.0;   // class-0 voxel: −log softmax(1, 0, 0)[0]
  l[0][1][0][0][1] = -1.0;  // class-1 voxel: −log softmax(0, −1, 0)[1]
  const torch::Tensor gt = torch::tensor({0, 1, 2}, torch::kInt64).view({1, 1, 1, 3});
  const double a = -std::log(std::exp(1.0) / (std::exp(1.0) + 2));
  const double b = -std::log(std::exp(-1.0) / (std::exp(-1.0) + 2));
  StepLosses plain, weighted;
  internal::semanticLoss(l, gt, 2, 1.0, &plain);
  internal::semanticLoss(l, gt, 2, 1.0, &weighted, torch::tensor({3.f, 1.f, 1.f}));
  EXPECT_NEAR(plain.semantic, (a + b) / 2, 1e-6);
  EXPECT_NEAR(weighted.semantic, (3 * a + b) / 4, 1e-6);
  EXPECT_NEAR(weighted.free, plain.free, 1e-7);
}

TEST(ReconstructionModel, TiledInferenceCoversEveryVoxelLikeUntiled) {
  // An untrained model couples voxels only weakly; this checks the tile bookkeeping (every voxel
  // written once, from the tile that owns it) on an awkward size. Agreement of a trained model
  // against the margin is tested in trainer_test and measured in bench_nn --margin-curve.
  ReconstructionModel m = ReconstructionModel::create(config(SensorFusion::kLearned, {"k", "s"}, 6), 7);
  const core::SceneVolumes scene = randomScene({"k", "s"}, {37, 29, 11}, 9);
  const Reconstruction whole = m.reconstruct(scene);
  ReconstructOptions o;
  o.tile_voxels = 8;
  o.margin_voxels = 6;
  const Reconstruction tiled = m.reconstruct(scene, o);
  EXPECT_EQ(whole.tiles, 1);
  EXPECT_EQ(tiled.tiles, 5 * 4);
  EXPECT_EQ(tiled.margin_voxels, 6);
  size_t same = 0;
  for (size_t v = 0; v < whole.labels.labels.size(); ++v) same += whole.labels.labels[v] == tiled.labels.labels[v];
  EXPECT_GE(double(same) / whole.labels.labels.size(), 0.999);
  for (size_t s = 0; s < 2; ++s)
    for (size_t v = 0; v < whole.confidences[s].size(); ++v)
      ASSERT_NEAR(whole.confidences[s][v], tiled.confidences[s][v], 1e-5);  // per-voxel MLP
  // A memory budget too small for the whole scene picks tiles by itself.
  ReconstructOptions budget;
  budget.memory_budget_bytes = m.inferenceBytesPerVoxel() * 37 * 29 * 12 / 2;
  budget.margin_voxels = 4;
  EXPECT_GT(m.reconstruct(scene, budget).tiles, 1);
}

TEST(ReconstructionModel, ABorderIsTheSceneRunZeroPaddedAndCutBack) {
  // The network sees `border` unobserved voxels beyond every face; the output is the scene's.
  // The same as padding the scene with unobserved voxels by hand and keeping its interior.
  ReconstructionModel m = ReconstructionModel::create(config(SensorFusion::kLearned, {"k", "s"}, 6), 7);
  const core::SceneVolumes scene = randomScene({"k", "s"}, {21, 18, 10}, 9);
  const int b = 2 * m.config().levelMultiple();
  ReconstructOptions o;
  o.border_voxels = b;
  const Reconstruction bordered = m.reconstruct(scene, o);
  const Eigen::Vector3i pad = Eigen::Vector3i::Constant(b);
  const core::SceneVolumes padded = core::DenseSceneTiles(scene).cut(-pad, scene.grid.dims + pad);
  const Reconstruction reference = m.reconstruct(padded);
  const Reconstruction plain = m.reconstruct(scene);
  EXPECT_EQ(bordered.border_voxels, b);
  EXPECT_EQ(plain.border_voxels, 0);
  EXPECT_TRUE(bordered.grid == scene.grid);
  const int64_t K = bordered.num_labels;
  size_t differs_from_plain = 0;
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 18; ++y)
      for (int x = 0; x < 21; ++x) {
        const int64_t v = scene.grid.index(x, y, z), r = padded.grid.index(x + b, y + b, z + b);
        for (int64_t k = 0; k < K; ++k) {
          ASSERT_NEAR(bordered.probabilities[size_t(v * K + k)], reference.probabilities[size_t(r * K + k)], 1e-6);
          differs_from_plain += std::abs(bordered.probabilities[size_t(v * K + k)] - plain.probabilities[size_t(v * K + k)]) > 1e-4;
        }
        ASSERT_NEAR(bordered.confidences[0][size_t(v)], reference.confidences[0][size_t(r)], 1e-6);
      }
  // Without the border the faces are the network's padding, which changes what it computes there.
  EXPECT_GT(differs_from_plain, 0u);
  // Tiles reach past the faces too: with a margin that makes every tile's box the whole bordered
  // scene, each tile computes what the untiled run does, so only the bookkeeping of cores and
  // border can differ.
  ReconstructOptions tiled = o;
  tiled.tile_voxels = 8;
  tiled.margin_voxels = 32;
  const Reconstruction t = m.reconstruct(scene, tiled);
  EXPECT_EQ(t.tiles, 3 * 3);
  EXPECT_EQ(t.border_voxels, b);
  for (size_t i = 0; i < t.probabilities.size(); ++i) ASSERT_NEAR(t.probabilities[i], bordered.probabilities[i], 1e-6) << i;
  // A border is at most the tile margin.
  o.margin_voxels = m.config().levelMultiple();
  EXPECT_EQ(m.reconstruct(scene, o).border_voxels, m.config().levelMultiple());
}

/// The dense tiles of a scene, claiming every box observed: every tile is run.
class EveryTileRun : public core::DenseSceneTiles {
 public:
  using core::DenseSceneTiles::DenseSceneTiles;
  bool observedIn(const Eigen::Vector3i&, const Eigen::Vector3i&) const override { return true; }
};

TEST(ReconstructionModel, TilesWithoutDataGetExactlyTheResponseOfRunningThem) {
  ReconstructionModel m = ReconstructionModel::create(config(SensorFusion::kLearned, {"k", "s"}, 6), 3);
  core::SceneVolumes scene = randomScene({"k", "s"}, {61, 45, 11}, 5);
  // Observations only in the corner x, y < 12.
  for (auto& v : scene.sensors)
    for (int64_t i = 0; i < scene.grid.numVoxels(); ++i) {
      const Eigen::Vector3i c = scene.grid.coords(i);
      if (c.x() < 12 && c.y() < 12) continue;
      v.count[size_t(i)] = 0;
      std::fill_n(v.data_term.begin() + i * 4, 4, 0.f);
      std::fill_n(v.features.begin() + i * core::kNumFeatures, core::kNumFeatures, 0.f);
    }
  ReconstructOptions o;
  o.tile_voxels = 8;
  o.margin_voxels = 6;
  size_t last_done = 0, last_total = 0;
  o.progress = [&](size_t done, size_t total) { last_done = done, last_total = total; };
  const Reconstruction skipped = m.reconstruct(core::DenseSceneTiles(scene), o);
  const Reconstruction run = m.reconstruct(EveryTileRun(scene), o);
  // 8 × 6 tiles of 8 voxels; a box (core ± 6) holds data when its core starts below 12 + 6.
  EXPECT_EQ(skipped.tiles, 48);
  EXPECT_EQ(skipped.tiles_without_data, 48 - 3 * 3);
  EXPECT_EQ(run.tiles_without_data, 0);
  EXPECT_EQ(last_done, last_total);
  EXPECT_EQ(skipped.probabilities, run.probabilities);
  EXPECT_EQ(skipped.confidences, run.confidences);
}

}  // namespace
}  // namespace semfuse::nn
