#include "nn/internal/training_step.h"

namespace semfuse::nn::internal {

torch::Tensor semanticLoss(const torch::Tensor& logits, const torch::Tensor& ground_truth,
                           int64_t free_label, double free_weight, StepLosses* parts,
                           const torch::Tensor& class_weights) {
  const torch::Tensor log_p = torch::log_softmax(logits, 1);
  const torch::Tensor target = ground_truth.clamp_min(0).unsqueeze(1);
  const torch::Tensor nll = -log_p.gather(1, target).squeeze(1);
  const torch::Tensor occupied = (ground_truth >= 0) & (ground_truth != free_label);
  const torch::Tensor free = ground_truth == free_label;
  auto masked_mean = [&](const torch::Tensor& mask) {
    const torch::Tensor m = mask.to(nll.scalar_type());
    return (nll * m).sum() / m.sum().clamp_min(1.0);
  };
  torch::Tensor l_s;
  if (class_weights.defined()) {
    const torch::Tensor w = class_weights.to(nll.scalar_type()).index({target.squeeze(1)}) *
                            occupied.to(nll.scalar_type());
    l_s = (nll * w).sum() / w.sum().clamp_min(1e-12);
  } else {
    l_s = masked_mean(occupied);
  }
  const torch::Tensor l_f = masked_mean(free);
  const torch::Tensor loss = l_s + free_weight * l_f;
  if (parts) {
    parts->semantic = l_s.item<double>();
    parts->free = l_f.item<double>();
    parts->loss = loss.item<double>();
  }
  return loss;
}

StepLosses trainingStep(SemanticFusionNetImpl& net, torch::optim::Optimizer& optimizer,
                        const std::vector<TrainingBatch>& batches, double free_weight,
                        const torch::Tensor& class_weights,
                        const std::function<void()>& after_backward) {
  optimizer.zero_grad();
  StepLosses mean;
  const double n = static_cast<double>(batches.size());
  for (const TrainingBatch& batch : batches) {
    const torch::Tensor f = net.fuse(batch.sensors);
    const torch::Tensor logits = net.logits(f);
    StepLosses losses;
    const torch::Tensor loss = semanticLoss(logits, batch.ground_truth, net.config().labels.freeLabel(),
                                            free_weight, &losses, class_weights);
    (batches.size() > 1 ? loss / n : loss).backward();
    mean.loss += losses.loss / n;
    mean.semantic += losses.semantic / n;
    mean.free += losses.free / n;
  }
  if (after_backward) after_backward();
  optimizer.step();
  return mean;
}

}  // namespace semfuse::nn::internal
