// The rules of the reconstruct job: which sensors a model reads, and the confidence
// statistics every result records.
#include "learned/reconstruct_job.h"

#include "common/test_data.h"
#include "common/wall_dataset.h"
#include "core/error.h"

#include "io/result_summary.h"
#include "sim/simulated_dataset.h"
#include <filesystem>
#include <gtest/gtest.h>

#include <fstream>

namespace semfuse::pipeline {
namespace {

nn::ModelConfig model(nn::SensorFusion fusion, std::vector<std::string> sensors) {
  nn::ModelConfig c;
  c.labels.classes = {"wall"};
  c.fusion = fusion;
  c.sensors = std::move(sensors);
  return c;
}

TEST(ChooseSensors, RequestedThenTheModelsThenAStandardModelAveragesAll) {
  core::Dataset ds = test::wallDataset(1);  // sensor "cam"
  test::addWallSensor(ds, "cam2", 1);
  const nn::ModelConfig standard = model(nn::SensorFusion::kStandard, {"kinect"});
  const nn::ModelConfig learned = model(nn::SensorFusion::kLearned, {"kinect", "stereo"});

  SensorChoice c = chooseSensors(standard, ds, {"cam2"});
  EXPECT_EQ(c.sensors, std::vector<std::string>{"cam2"});
  EXPECT_FALSE(c.averages_all_of_the_dataset);
  // The dataset has none of the standard model's sensors: average all of the dataset's.
  c = chooseSensors(standard, ds, {});
  EXPECT_EQ(c.sensors, (std::vector<std::string>{"cam", "cam2"}));
  EXPECT_TRUE(c.averages_all_of_the_dataset);
  // A learned model keeps its sensors (its confidence networks are per sensor).
  c = chooseSensors(learned, ds, {});
  EXPECT_TRUE(c.sensors.empty());
  EXPECT_FALSE(c.averages_all_of_the_dataset);
  // A standard model whose sensor the dataset has keeps it.
  c = chooseSensors(model(nn::SensorFusion::kStandard, {"cam2"}), ds, {});
  EXPECT_TRUE(c.sensors.empty());
}

TEST(DefaultModelPath, TheModelOfTheSensorSetThenTheSingleSensorDefault) {
  test::TempDir dir;
  const std::string d = dir.path().string();
  const core::LabelSet semantic{{"floor", "wall"}};
  EXPECT_THROW(defaultModelPath(d, {}, semantic), core::ModelError);
  std::ofstream(dir / "kinect.standard.pt") << "x";
  EXPECT_EQ(defaultModelPath(d, {}, semantic), d + "/kinect.standard.pt");
  EXPECT_EQ(defaultModelPath(d, {"kinect", "noisy-kinect"}, semantic), d + "/kinect.standard.pt");
  std::ofstream(dir / "kinect+noisy-kinect.standard.pt") << "x";
  EXPECT_EQ(defaultModelPath(d, {"kinect", "noisy-kinect"}, semantic), d + "/kinect+noisy-kinect.standard.pt");
  std::ofstream(dir / "kinect+noisy-kinect.learned.pt") << "x";
  EXPECT_EQ(defaultModelPath(d, {"kinect", "noisy-kinect"}, semantic), d + "/kinect+noisy-kinect.learned.pt");
  EXPECT_EQ(defaultModelPath(d, {"noisy-kinect", "kinect"}, semantic), d + "/kinect.standard.pt");  // as named
  EXPECT_EQ(defaultModelPath(d, {}, semantic), d + "/kinect.standard.pt");
}

TEST(DefaultModelPath, DepthWithoutSemanticsGetsAGeometryModelOrAnErrorSayingSo) {
  test::TempDir dir;
  const std::string d = dir.path().string();
  const core::LabelSet geometry = core::LabelSet::geometry();
  EXPECT_TRUE(geometry.isGeometry());
  EXPECT_EQ(geometry.numLabels(), 2);
  EXPECT_FALSE((core::LabelSet{{"wall"}}).isGeometry());
  std::ofstream(dir / "kinect.standard.pt") << "x";  // a semantic model never serves K = 2 data
  try {
    defaultModelPath(d, {"kinect"}, geometry);
    ADD_FAILURE() << "no geometry model, no error";
  } catch (const core::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("without semantics"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("kinect.geometry.pt"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "kinect.geometry.pt") << "x";
  EXPECT_EQ(defaultModelPath(d, {}, geometry), d + "/kinect.geometry.pt");
  EXPECT_EQ(defaultModelPath(d, {"kinect", "noisy-kinect"}, geometry), d + "/kinect.geometry.pt");
  std::ofstream(dir / "kinect+noisy-kinect.geometry.pt") << "x";
  std::ofstream(dir / "kinect+noisy-kinect.learned.pt") << "x";
  EXPECT_EQ(defaultModelPath(d, {"kinect", "noisy-kinect"}, geometry), d + "/kinect+noisy-kinect.geometry.pt");
}

TEST(ConfidenceStats, OverObservedVoxelsOnly) {
  const ConfidenceStats s = confidenceStats({0.5f, 2.f, 9.f, 1.f, 0.f}, {1, 3, 0, 2, 0});
  EXPECT_EQ(s.observed_voxels, 3);
  EXPECT_DOUBLE_EQ(s.mean_observed, 3.5 / 3);
  EXPECT_EQ(s.max, 2.f);  // the unobserved 9 does not count
  const ConfidenceStats none = confidenceStats({1.f, 1.f}, {0, 0});
  EXPECT_EQ(none.observed_voxels, 0);
  EXPECT_EQ(none.mean_observed, 0.0);
  EXPECT_EQ(none.max, 0.f);
}

// --weighting end to end: a standard model fuses with the hand-crafted weights (recorded in
// summary.json), a learned one refuses them before any fusing.
TEST(ReconstructToDirectory, HandCraftedWeightingForStandardModelsOnly) {
  test::TempDir dir;
  sim::SimulationOptions o;
  o.seed = 3;
  o.frames = 8;
  o.width = 64;
  o.height = 48;
  o.voxel_size_m = 0.2;
  o.sensors = {"kinect", "noisy-kinect"};
  const sim::SimulatedScene s = sim::simulateScene(o, sim::sensorSpecs(o), 0);
  nn::ModelConfig c;
  c.labels = s.dataset.labels;
  c.sensors = {"kinect", "noisy-kinect"};
  c.iterations = 2;
  c.voxel_size_m = 0.2;
  nn::ReconstructionModel standard = nn::ReconstructionModel::create(c, 0);
  ReconstructRequest r;
  r.weighting = FusionWeighting::kInverseVariance;
  const std::string out = (dir.path() / "standard").string();
  std::filesystem::create_directories(out);
  reconstructToDirectory(standard, "standard.pt", s.dataset, r, {"test", "auto"}, out, {});
  EXPECT_EQ(io::readSummary(out).at("weighting"), "inverse-variance");

  c.fusion = nn::SensorFusion::kLearned;
  nn::ReconstructionModel learned = nn::ReconstructionModel::create(c, 0);
  const std::string out2 = (dir.path() / "learned").string();
  std::filesystem::create_directories(out2);
  try {
    reconstructToDirectory(learned, "learned.pt", s.dataset, r, {"test", "auto"}, out2, {});
    FAIL() << "a learned model took hand-crafted weights";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("learned.pt"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(out2 + "/summary.json"));
}

}  // namespace
}  // namespace semfuse::pipeline
