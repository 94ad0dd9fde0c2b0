#pragma once
/// @file ReconstructionModel's internals, shared with the trainer. Internal: includes LibTorch.

#include "nn/internal/semantic_fusion_net.h"
#include "nn/reconstruction_model.h"

#include <torch/torch.h>

#include <array>
#include <vector>

namespace semfuse::nn {

struct ReconstructionModel::Impl {
  explicit Impl(const ModelConfig& config) : net(config) {}
  internal::SemanticFusionNet net;
  nlohmann::json training;  ///< null unless loaded from a checkpoint that has one
};

namespace internal {

/// The model's sensors of a scene as whole-scene tensors [1, C, nz, ny, nx] (in the model's
/// sensor order; features only when the model needs them). Throws core::ModelError like
/// ReconstructionModel::checkCompatible.
std::vector<SensorTensors> sceneTensors(const SemanticFusionNetImpl& net, const core::SceneVolumes& scene);

/// Writes the model (config, training record, weights, optionally an optimiser's state and the
/// moving average of the weights) to `path` atomically.
void writeCheckpoint(const std::string& path, SemanticFusionNetImpl& net,
                     const nlohmann::json& training, torch::optim::Optimizer* optimizer,
                     const std::vector<torch::Tensor>* ema = nullptr);
/// The moving average saved with a checkpoint (`count` tensors), or empty when it has none.
std::vector<torch::Tensor> readEma(const std::string& path, size_t count);
/// Restores the optimiser state saved with a checkpoint (training resume); throws
/// core::ModelError when the checkpoint has none.
void readOptimizerState(const std::string& path, torch::optim::Optimizer& optimizer);

}  // namespace internal
}  // namespace semfuse::nn
