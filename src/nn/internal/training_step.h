#pragma once
/// @file The trainer's unit of work: one batch through forward, loss, backward and the optimiser.
/// Kept free of data loading and bookkeeping so that data-parallel training (gradients
/// all-reduced across processes with c10d between backward and the optimiser step) can wrap it
/// unchanged. Internal: includes LibTorch.

#include "nn/internal/semantic_fusion_net.h"
#include "nn/trainer.h"

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace semfuse::nn::internal {

struct TrainingBatch {
  std::vector<SensorTensors> sensors;  ///< [N, C, D, H, W] each, in the model's sensor order
  torch::Tensor ground_truth;          ///< [N, D, H, W] int64, label index or −1 (unknown)
};

/// L = L_s + λ_f L_f (docs/method.md §6): mean cross-entropy of log_softmax(logits) over the
/// ground-truth occupied voxels (L_s) and over the free voxels (L_f); unknown voxels (−1) are
/// excluded; a term without voxels is 0. With `class_weights` ([K], defined), L_s is the mean
/// weighted by the weight of each voxel's class. Fills `parts` with the detached values.
torch::Tensor semanticLoss(const torch::Tensor& logits, const torch::Tensor& ground_truth,
                           int64_t free_label, double free_weight, StepLosses* parts = nullptr,
                           const torch::Tensor& class_weights = {});

/// zero_grad → for each batch: fuse + reconstruct → loss / n → backward (gradients summed over
/// the n batches: one effective batch) → `after_backward` (e.g. a gradient all-reduce) →
/// optimiser step. Returns the losses averaged over the batches.
StepLosses trainingStep(SemanticFusionNetImpl& net, torch::optim::Optimizer& optimizer,
                        const std::vector<TrainingBatch>& batches, double free_weight,
                        const torch::Tensor& class_weights = {},
                        const std::function<void()>& after_backward = {});

}  // namespace semfuse::nn::internal
