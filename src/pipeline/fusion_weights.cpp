#include "pipeline/fusion_weights.h"

#include "sim/sensor_models.h"

#include <cmath>
#include <stdexcept>

namespace semfuse::pipeline {

FusionWeighting parseFusionWeighting(const std::string& s) {
  if (s == "model") return FusionWeighting::kModel;
  if (s == "inverse-variance") return FusionWeighting::kInverseVariance;
  if (s == "inverse-depth") return FusionWeighting::kInverseDepthSquared;
  throw std::invalid_argument("unknown weighting '" + s + "' (model, inverse-variance, inverse-depth)");
}

std::string toString(FusionWeighting w) {
  switch (w) {
    case FusionWeighting::kModel: return "model";
    case FusionWeighting::kInverseVariance: return "inverse-variance";
    case FusionWeighting::kInverseDepthSquared: return "inverse-depth";
  }
  return "?";
}

void applyFusionWeighting(core::SceneVolumes& scene, const core::Dataset& dataset, FusionWeighting weighting) {
  for (core::SensorVolumes& s : scene.sensors) {
    s.weight.clear();
    if (weighting == FusionWeighting::kModel) continue;
    if (s.mean_depth.size() != s.count.size())
      throw std::invalid_argument("sensor '" + s.name + "': no mean depths to weight by (fuse with features)");
    const core::SensorInfo& info = dataset.sensor(s.name).info();
    if (weighting == FusionWeighting::kInverseVariance)  // fails early for a model without noise model
      sim::depthSigma(info.model, 1.0, info.intrinsics.fx, info.stereo_baseline_m);
    s.weight.assign(s.count.size(), 0.f);
    for (size_t v = 0; v < s.count.size(); ++v) {
      if (s.count[v] <= 0) continue;
      const double z = core::clampedDepth(s.mean_depth[v]);
      const double r = 1.0 / z;
      s.weight[v] = static_cast<float>(
          weighting == FusionWeighting::kInverseVariance
              ? core::inverseVarianceWeight(sim::depthSigma(info.model, z, info.intrinsics.fx, info.stereo_baseline_m))
              : r * r);
    }
  }
}

core::DepthSigmaPolynomial depthSigmaPolynomial(const core::SensorInfo& info) {
  const auto sigma = [&](double z) {
    return sim::depthSigma(info.model, z, info.intrinsics.fx, info.stereo_baseline_m);
  };
  // The quadratic through D = 1, 2, 3 m (Newton's divided differences), then checked elsewhere.
  const double s1 = sigma(1), s2 = sigma(2), s3 = sigma(3);
  const double c2 = (s3 - 2 * s2 + s1) / 2;
  const double c1 = (s2 - s1) - 3 * c2;
  const double c0 = s1 - c1 - c2;
  const core::DepthSigmaPolynomial c{c0, c1, c2};
  for (double z : {0.3, 0.7, 4.5, 8.0})
    if (std::abs(core::depthSigma(c, z) - sigma(z)) > 1e-9 * sigma(z))
      throw std::invalid_argument("sensor '" + info.name + "': the noise model of '" + info.model +
                                  "' is not a quadratic in depth");
  return c;
}

}  // namespace semfuse::pipeline
