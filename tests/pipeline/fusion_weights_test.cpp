// Hand-crafted sensor weightings (pipeline/fusion_weights.h): exact weights from the sensors'
// noise models and mean measured depths.
#include "pipeline/fusion_weights.h"

#include "sim/sensor_models.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace semfuse::pipeline {
namespace {

core::Dataset twoSensors(const std::string& model_b) {
  core::Dataset ds;
  ds.root = "test";
  for (const auto& [name, model] : {std::pair<std::string, std::string>{"a", "kinect"}, {"b", model_b}}) {
    core::SensorInfo info;
    info.name = name;
    info.model = model;
    info.intrinsics.width = 320;
    info.intrinsics.height = 240;
    info.intrinsics.fx = info.intrinsics.fy = 292.5;
    info.stereo_baseline_m = model.rfind("stereo", 0) == 0 ? 0.12 : 0;
    ds.sensors.emplace_back(info, std::vector<double>{}, std::vector<core::RigidTransform>{},
                            core::SensorStream::Loader{});
  }
  return ds;
}

core::SceneVolumes scene(bool with_depth) {
  core::SceneVolumes s;
  s.grid.voxel_size_m = 0.1;
  s.grid.dims = {3, 1, 1};
  s.labels.classes = {"x"};
  for (const char* name : {"a", "b"}) {
    core::SensorVolumes v;
    v.name = name;
    v.data_term.assign(3 * 2, 0.f);
    v.count = {1, 2, 0};
    if (with_depth) v.mean_depth = {1.f, 2.f, 0.f};
    s.sensors.push_back(v);
  }
  return s;
}

TEST(FusionWeights, InverseVarianceFollowsEachSensorsNoiseModel) {
  const core::Dataset ds = twoSensors("stereo-sgbm");
  core::SceneVolumes s = scene(true);
  applyFusionWeighting(s, ds, FusionWeighting::kInverseVariance);
  auto expected = [](const std::string& model, double z, double b) {
    const double r = 0.01 / sim::depthSigma(model, z, 292.5, b);
    return static_cast<float>(r * r);
  };
  EXPECT_FLOAT_EQ(s.sensors[0].weight[0], expected("kinect", 1.0, 0));
  EXPECT_FLOAT_EQ(s.sensors[0].weight[1], expected("kinect", 2.0, 0));
  EXPECT_FLOAT_EQ(s.sensors[1].weight[1], expected("stereo-sgbm", 2.0, 0.12));
  EXPECT_EQ(s.sensors[0].weight[2], 0.f);  // unobserved
  // At 2 m the Kinect is the better sensor by its model: (0.0570 / 0.00606)² ≈ 88 times.
  const double sk = 0.0012 + 0.0019 * 1.6 * 1.6, ss = 4 * 0.5 / (292.5 * 0.12);
  EXPECT_NEAR(s.sensors[0].weight[1] / s.sensors[1].weight[1], (ss / sk) * (ss / sk), 1e-3);

  applyFusionWeighting(s, ds, FusionWeighting::kInverseDepthSquared);
  EXPECT_FLOAT_EQ(s.sensors[1].weight[0], 1.f);
  EXPECT_FLOAT_EQ(s.sensors[1].weight[1], 0.25f);
  applyFusionWeighting(s, ds, FusionWeighting::kModel);
  EXPECT_TRUE(s.sensors[0].weight.empty());
}

TEST(FusionWeights, NeedMeanDepthsAndANoiseModel) {
  core::SceneVolumes without = scene(false);
  EXPECT_THROW(applyFusionWeighting(without, twoSensors("kinect"), FusionWeighting::kInverseDepthSquared),
               std::invalid_argument);
  core::SceneVolumes real = scene(true);
  EXPECT_THROW(applyFusionWeighting(real, twoSensors("real"), FusionWeighting::kInverseVariance), std::invalid_argument);
  applyFusionWeighting(real, twoSensors("real"), FusionWeighting::kInverseDepthSquared);  // any sensor
  EXPECT_FLOAT_EQ(real.sensors[1].weight[0], 1.f);
  EXPECT_EQ(parseFusionWeighting("inverse-variance"), FusionWeighting::kInverseVariance);
  EXPECT_THROW(parseFusionWeighting("magic"), std::invalid_argument);
}

TEST(FusionWeights, NoiseModelsAreQuadraticsInDepthThatAModelCanCarry) {
  const core::Dataset ds = twoSensors("stereo-sgbm");
  for (const auto& sensor : ds.sensors) {
    const core::SensorInfo& info = sensor.info();
    const core::DepthSigmaPolynomial c = depthSigmaPolynomial(info);
    for (double z : {0.4, 1.0, 2.7, 6.0})
      EXPECT_NEAR(core::depthSigma(c, z), sim::depthSigma(info.model, z, 292.5, info.stereo_baseline_m), 1e-12) << info.model;
  }
  // Stereo: σ = 0.5 px · D² / (f b), nothing else.
  const core::DepthSigmaPolynomial stereo = depthSigmaPolynomial(ds.sensors[1].info());
  EXPECT_NEAR(stereo[0], 0, 1e-12);
  EXPECT_NEAR(stereo[1], 0, 1e-12);
  EXPECT_NEAR(stereo[2], 0.5 / (292.5 * 0.12), 1e-12);
  EXPECT_THROW(depthSigmaPolynomial(twoSensors("real").sensors[1].info()), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::pipeline
