// The rules of the reconstruct job: which sensors a model reads, and the confidence
// statistics every result records.
#include "pipeline/reconstruct_job.h"

#include "common/wall_dataset.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace semfuse::pipeline
