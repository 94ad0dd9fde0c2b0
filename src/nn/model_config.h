#pragma once
/// @file What a trained model is: its label set, sensors, feature groups and solver settings.
/// Torch-free; stored as JSON inside every checkpoint (docs/model.md).

#include "core/depth_noise.h"
#include "core/label_set.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace semfuse::nn {

/// Which of the 15 per-sensor features (core/feature_volume.h) feed the confidence networks:
/// the paper's ablation groups d (depth patch, 9), g (gradient statistics, 2) and n (stereo
/// NCC, 2), our groups o (fraction of observations through isolated pixels, 1) and z (mean
/// measured depth, 1), plus log(1 + n_s) of the observation count as an optional extra input.
struct FeatureSelection {
  bool depth = true;
  bool gradient = true;
  bool ncc = true;
  bool log_count = false;
  /// Off unless listed, so checkpoints written before these groups existed keep their inputs.
  bool isolation = false;
  bool measured_depth = false;

  /// Parses "d,g,n" style lists (letters d, g, n, o, z and "count"); throws std::invalid_argument
  /// naming an unknown group or an empty list.
  static FeatureSelection parse(const std::string& groups);
  std::string toString() const;  ///< e.g. "d,g" or "d,g,n,o,z,count"
  /// Indices into the 15 features of the selected groups, in order.
  std::vector<int> featureIndices() const;
  /// Inputs of a confidence network: featureIndices().size() + log_count.
  int numInputs() const;
};

/// How the sensors' data terms are combined in front of the reconstruction network.
enum class SensorFusion {
  kStandard,  ///< uniform mean over the sensors observing a voxel (Cherabier et al. baseline)
  kLearned,   ///< f = Σ_s c_s ∘ f_s / Σ_s c_s, one confidence network per sensor (paper §3.1, eq. 1)
};

struct ModelConfig {
  /// The label set; the network has K = labels.numLabels() channels.
  core::LabelSet labels;
  SensorFusion fusion = SensorFusion::kStandard;
  /// The sensors the model was trained with, in input order (learned models need exactly these).
  std::vector<std::string> sensors;
  FeatureSelection features;
  /// Learned models only, optional: each sensor's axial noise σ_z(D) (one polynomial per sensor,
  /// in `sensors` order). Given, a confidence is a learned correction of the inverse-variance
  /// weight, c_s = (σ_ref / σ_z,s(D̄))² · MLP_s(features) at the voxel's mean measured depth D̄
  /// (feature 14); the MLP starts at ≈ 1, so training starts from the 1/σ² baseline instead of
  /// from the uniform mean. Empty: c_s = MLP_s(features).
  std::vector<core::DepthSigmaPolynomial> depth_sigma;
  // Solver (docs/method.md §5).
  int levels = 3;
  int iterations = 50;
  double sigma = 0.2;
  double tau = 0.2;
  double softmax_scale = 10.0;
  bool exact_adjoint = false;
  // Fusion settings the training data was made with; reconstruct uses them by default.
  double voxel_size_m = 0.05;
  double band_voxels = 2.0;

  int levelMultiple() const { return 1 << (levels - 1); }
  /// Throws std::invalid_argument on an impossible configuration.
  void validate() const;
};

nlohmann::json toJson(const ModelConfig& config);
/// Throws std::invalid_argument naming the offending field.
ModelConfig modelConfigFromJson(const nlohmann::json& j);
std::string toString(SensorFusion fusion);  ///< "standard" / "learned"
SensorFusion parseSensorFusion(const std::string& s);

}  // namespace semfuse::nn
