#pragma once
/// @file The whole learned model as one LibTorch module: per-sensor confidence networks
/// (docs/method.md §4), the confidence-weighted (or uniform) combination of the sensors' data terms,
/// and the primal-dual reconstruction network (§5). Internal: includes LibTorch.

#include "nn/internal/primal_dual_net.h"
#include "nn/model_config.h"

#include <torch/torch.h>

#include <vector>

namespace semfuse::nn::internal {

/// One sensor's input, NCDHW.
struct SensorTensors {
  torch::Tensor data_term;  ///< [N, K, D, H, W], mean data term (0 where unobserved)
  torch::Tensor features;   ///< [N, 13, D, H, W] raw features; undefined for standard models
  torch::Tensor count;      ///< [N, 1, D, H, W] observation count n_s
  /// [N, 1, D, H, W] hand-crafted fusion weights replacing standard fusion's observed
  /// indicator (core::SensorVolumes::weight); undefined: the model's own fusion.
  torch::Tensor weight;
};

/// 13 → 100 → 50 → 20 → 10 → 1 (fewer inputs for feature-group ablations), ReLU after every
/// layer so that c ≥ 0; the last layer starts with tiny weights and bias 1 (c ≈ 1 at the start).
class ConfidenceNetImpl : public torch::nn::Module {
 public:
  explicit ConfidenceNetImpl(int64_t num_inputs);
  /// [M, F] standardised features → [M] confidences.
  torch::Tensor forward(const torch::Tensor& x);

 private:
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(ConfidenceNet);

class SemanticFusionNetImpl : public torch::nn::Module {
 public:
  explicit SemanticFusionNetImpl(const ModelConfig& config);

  /// The combined data term f [N, K, D, H, W] = Σ_s c_s ∘ f_s / Σ_s c_s: c_s from the confidence
  /// networks (learned models; paper eq. 1) or 1 on observed voxels (standard: the mean).
  /// `confidences` (if given) receives c_s [N, 1, D, H, W] per sensor (0 where unobserved;
  /// empty for standard models).
  torch::Tensor fuse(const std::vector<SensorTensors>& sensors,
                     std::vector<torch::Tensor>* confidences = nullptr);
  /// c_s on the observed voxels of sensor s only (count > 0), scattered into [N, 1, D, H, W].
  torch::Tensor confidence(size_t s, const SensorTensors& sensor);
  /// Decoder logits s·u₀ + R′(u₀) of the reconstruction for the fused data term f.
  torch::Tensor logits(const torch::Tensor& f);

  /// The raw (unstandardised) confidence inputs of the observed voxels, [M, F] (for the
  /// standardisation statistics computed on the training set).
  torch::Tensor rawInputs(const SensorTensors& sensor) const;
  /// Sets sensor s's standardisation (x − mean) / std, both [F].
  void setStandardisation(size_t s, const torch::Tensor& mean, const torch::Tensor& std);

  const ModelConfig& config() const { return config_; }
  /// Standard models: the sensors to average (no weights depend on them).
  void setStandardSensors(const std::vector<std::string>& sensors);
  PrimalDualNet& net() { return net_; }
  /// Learned models only.
  ConfidenceNet& confidenceNet(size_t s) { return confidence_.at(s); }
  /// The reconstruction network's parameters (without the confidence networks).
  std::vector<torch::Tensor> reconstructionParameters() { return net_->parameters(); }

 private:
  ModelConfig config_;
  PrimalDualNet net_{nullptr};
  std::vector<ConfidenceNet> confidence_;
  std::vector<torch::Tensor> feature_mean_, feature_std_;  // registered buffers, one per sensor
  torch::Tensor feature_index_;                             // int64 [F_selected]
};
TORCH_MODULE(SemanticFusionNet);

}  // namespace semfuse::nn::internal
