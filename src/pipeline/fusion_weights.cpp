#include "pipeline/fusion_weights.h"

#include "sim/sensor_models.h"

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
    constexpr double kSigmaRef = 0.01;
    if (weighting == FusionWeighting::kInverseVariance)  // fails early for a model without noise model
      sim::depthSigma(info.model, 1.0, info.intrinsics.fx, info.stereo_baseline_m);
    s.weight.assign(s.count.size(), 0.f);
    for (size_t v = 0; v < s.count.size(); ++v) {
      if (s.count[v] <= 0) continue;
      const double z = std::max(1e-3, static_cast<double>(s.mean_depth[v]));
      const double r = weighting == FusionWeighting::kInverseVariance
                           ? kSigmaRef / sim::depthSigma(info.model, z, info.intrinsics.fx, info.stereo_baseline_m)
                           : 1.0 / z;
      s.weight[v] = static_cast<float>(r * r);
    }
  }
}

}  // namespace semfuse::pipeline
