#include "nn/model_config.h"

#include "core/feature_volume.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace semfuse::nn {

FeatureSelection FeatureSelection::parse(const std::string& groups) {
  FeatureSelection f{false, false, false, false, false, false};
  std::stringstream ss(groups);
  std::string item;
  int n = 0;
  while (std::getline(ss, item, ',')) {
    if (item == core::kDepthPatchFeatures.name) f.depth = true;
    else if (item == core::kGradientFeatures.name) f.gradient = true;
    else if (item == core::kNccFeatures.name) f.ncc = true;
    else if (item == core::kIsolationFeatures.name) f.isolation = true;
    else if (item == core::kMeasuredDepthFeatures.name) f.measured_depth = true;
    else if (item == "count") f.log_count = true;
    else
      throw std::invalid_argument("unknown feature group '" + item +
                                  "' (expected d, g, n, o, z or count, e.g. --features d,g,n)");
    ++n;
  }
  if (n == 0 || f.numInputs() == 0)
    throw std::invalid_argument("no feature group selected (expected e.g. --features d,g,n)");
  return f;
}

std::string FeatureSelection::toString() const {
  std::string s;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!s.empty()) s += ",";
    s += name;
  };
  add(depth, core::kDepthPatchFeatures.name);
  add(gradient, core::kGradientFeatures.name);
  add(ncc, core::kNccFeatures.name);
  add(isolation, core::kIsolationFeatures.name);
  add(measured_depth, core::kMeasuredDepthFeatures.name);
  add(log_count, "count");
  return s;
}

std::vector<int> FeatureSelection::featureIndices() const {
  std::vector<int> idx;
  auto add = [&](bool on, const core::FeatureGroup& group) {
    if (!on) return;
    for (int i = 0; i < group.size; ++i) idx.push_back(group.first + i);
  };
  add(depth, core::kDepthPatchFeatures);
  add(gradient, core::kGradientFeatures);
  add(ncc, core::kNccFeatures);
  add(isolation, core::kIsolationFeatures);
  add(measured_depth, core::kMeasuredDepthFeatures);
  return idx;
}

int FeatureSelection::numInputs() const {
  return static_cast<int>(featureIndices().size()) + (log_count ? 1 : 0);
}

void ModelConfig::validate() const {
  if (labels.classes.empty()) throw std::invalid_argument("model config: no classes");
  if (sensors.empty()) throw std::invalid_argument("model config: no sensors");
  if (levels < 1 || levels > 6) throw std::invalid_argument("model config: levels must be in [1, 6]");
  if (iterations < 0) throw std::invalid_argument("model config: iterations must be >= 0");
  if (!(sigma > 0 && tau > 0 && softmax_scale > 0))
    throw std::invalid_argument("model config: sigma, tau and softmax_scale must be > 0");
  if (!(voxel_size_m > 0 && band_voxels > 0))
    throw std::invalid_argument("model config: voxel_size_m and band_voxels must be > 0");
  if (fusion == SensorFusion::kLearned && features.numInputs() == 0)
    throw std::invalid_argument("model config: a learned-confidence model needs feature groups");
  if (!depth_sigma.empty()) {
    if (fusion != SensorFusion::kLearned)
      throw std::invalid_argument("model config: a depth-noise confidence prior needs learned fusion");
    if (depth_sigma.size() != sensors.size())
      throw std::invalid_argument("model config: depth_sigma needs one polynomial per sensor");
    for (const auto& c : depth_sigma)
      for (double d : {0.1, 1.0, 10.0})
        if (!(core::depthSigma(c, d) > 0) || !std::isfinite(core::depthSigma(c, d)))
          throw std::invalid_argument("model config: depth_sigma must be positive and finite over 0.1–10 m");
  }
  for (size_t i = 0; i < sensors.size(); ++i)
    for (size_t j = i + 1; j < sensors.size(); ++j)
      if (sensors[i] == sensors[j])
        throw std::invalid_argument("model config: sensor '" + sensors[i] + "' listed twice");
}

std::string toString(SensorFusion fusion) {
  return fusion == SensorFusion::kLearned ? "learned" : "standard";
}

SensorFusion parseSensorFusion(const std::string& s) {
  if (s == "learned") return SensorFusion::kLearned;
  if (s == "standard") return SensorFusion::kStandard;
  throw std::invalid_argument("unknown sensor fusion '" + s + "' (expected standard or learned)");
}

nlohmann::json toJson(const ModelConfig& c) {
  return {{"classes", c.labels.classes},
          {"fusion", toString(c.fusion)},
          {"sensors", c.sensors},
          {"features", c.features.numInputs() ? c.features.toString() : ""},
          {"levels", c.levels},
          {"iterations", c.iterations},
          {"sigma", c.sigma},
          {"tau", c.tau},
          {"softmax_scale", c.softmax_scale},
          {"exact_adjoint", c.exact_adjoint},
          {"voxel_size_m", c.voxel_size_m},
          {"band_voxels", c.band_voxels},
          {"depth_sigma", c.depth_sigma}};
}

ModelConfig modelConfigFromJson(const nlohmann::json& j) {
  ModelConfig c;
  auto field = [&](const char* name) -> const nlohmann::json& {
    if (!j.contains(name)) throw std::invalid_argument(std::string("model config: missing '") + name + "'");
    return j.at(name);
  };
  try {
    c.labels.classes = field("classes").get<std::vector<std::string>>();
    c.fusion = parseSensorFusion(field("fusion").get<std::string>());
    c.sensors = field("sensors").get<std::vector<std::string>>();
    const std::string features = field("features").get<std::string>();
    c.features = features.empty() ? FeatureSelection{} : FeatureSelection::parse(features);
    c.levels = field("levels").get<int>();
    c.iterations = field("iterations").get<int>();
    c.sigma = field("sigma").get<double>();
    c.tau = field("tau").get<double>();
    c.softmax_scale = field("softmax_scale").get<double>();
    c.exact_adjoint = field("exact_adjoint").get<bool>();
    c.voxel_size_m = field("voxel_size_m").get<double>();
    c.band_voxels = field("band_voxels").get<double>();
    // Absent from checkpoints written before the prior existed: no prior.
    if (j.contains("depth_sigma")) c.depth_sigma = j.at("depth_sigma").get<std::vector<core::DepthSigmaPolynomial>>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("model config: ") + e.what());
  }
  c.validate();
  return c;
}

}  // namespace semfuse::nn
