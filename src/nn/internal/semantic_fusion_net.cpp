#include "nn/internal/semantic_fusion_net.h"

#include "core/depth_noise.h"
#include "core/feature_volume.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace semfuse::nn::internal {

namespace {
constexpr int64_t kHidden[] = {100, 50, 20, 10};
constexpr double kLastLayerInitStd = 1e-3;  // c ≈ 1 + O(1e-3) at the start
// Σ c below this is clamped: |f| stays ≤ max_s |f_s| · Σ c / kMin, so f → 0 as Σ c → 0.
constexpr double kMinTotalConfidence = 1e-3;
}  // namespace

ConfidenceNetImpl::ConfidenceNetImpl(int64_t num_inputs) {
  int64_t in = num_inputs;
  int i = 0;
  for (int64_t out : kHidden) {
    layers_.push_back(register_module("fc" + std::to_string(i++), torch::nn::Linear(in, out)));
    in = out;
  }
  layers_.push_back(register_module("fc" + std::to_string(i), torch::nn::Linear(in, 1)));
  torch::NoGradGuard no_grad;
  layers_.back()->weight.normal_(0.0, kLastLayerInitStd);
  layers_.back()->bias.fill_(1.0);
}

torch::Tensor ConfidenceNetImpl::forward(const torch::Tensor& x) {
  auto run = [&](const torch::Tensor& rows) {
    torch::Tensor h = rows;
    for (auto& layer : layers_) {
      h = layer(h);
      h.relu_();
    }
    return h.squeeze(1);
  };
  // Without a graph, whole scenes go through in chunks whose activations (≤ 100 floats per
  // voxel) stay in cache: one pass over millions of voxels writes and rereads ~0.4 KB per voxel
  // and layer from memory (docs/benchmarks.md, bench_nn --confidence).
  constexpr int64_t kChunk = 8192;
  if (torch::GradMode::is_enabled() || x.size(0) <= kChunk) return run(x);
  torch::Tensor out = torch::empty({x.size(0)}, x.options());
  const bool inference = c10::InferenceMode::is_enabled();
  at::parallel_for(0, (x.size(0) + kChunk - 1) / kChunk, 1, [&](int64_t begin, int64_t end) {
    // Grad and inference mode are thread-local: the pool's threads take the caller's.
    c10::InferenceMode inference_mode(inference);
    torch::NoGradGuard no_grad;
    for (int64_t c = begin; c < end; ++c) {
      const int64_t a = c * kChunk, b = std::min(x.size(0), a + kChunk);
      out.slice(0, a, b).copy_(run(x.slice(0, a, b)));
    }
  });
  return out;
}

SemanticFusionNetImpl::SemanticFusionNetImpl(const ModelConfig& config) : config_(config) {
  config_.validate();
  PrimalDualNetOptions o(config_.labels.numLabels());
  o.levels(config_.levels)
      .iterations(config_.iterations)
      .sigma(config_.sigma)
      .tau(config_.tau)
      .softmax_scale(config_.softmax_scale)
      .exact_adjoint(config_.exact_adjoint)
      .checkpoint_segment(10);
  net_ = register_module("reconstruction", PrimalDualNet(o));
  if (config_.fusion == SensorFusion::kLearned) {
    const int64_t F = config_.features.numInputs();
    const auto idx = config_.features.featureIndices();
    feature_index_ = torch::tensor(std::vector<int64_t>(idx.begin(), idx.end()), torch::kInt64);
    for (size_t s = 0; s < config_.sensors.size(); ++s) {
      const std::string name = "sensor" + std::to_string(s);
      confidence_.push_back(register_module("confidence_" + name, ConfidenceNet(F)));
      feature_mean_.push_back(register_buffer("feature_mean_" + name, torch::zeros({F})));
      feature_std_.push_back(register_buffer("feature_std_" + name, torch::ones({F})));
    }
  }
}

torch::Tensor SemanticFusionNetImpl::rawInputs(const SensorTensors& sensor) const {
  // [N, C, D, H, W] → rows of observed voxels [M, C].
  const torch::Tensor mask = (sensor.count > 0).flatten();
  std::vector<torch::Tensor> parts;
  if (feature_index_.numel() > 0) {
    if (!sensor.features.defined())
      throw std::invalid_argument("the model's confidence networks need sensor features");
    parts.push_back(sensor.features.index_select(1, feature_index_));
  }
  if (config_.features.log_count) parts.push_back(torch::log1p(sensor.count));
  const torch::Tensor x = torch::cat(parts, 1);
  const int64_t F = x.size(1);
  return x.permute({0, 2, 3, 4, 1}).reshape({-1, F}).index({mask});
}

void SemanticFusionNetImpl::setStandardisation(size_t s, const torch::Tensor& mean,
                                               const torch::Tensor& std) {
  torch::NoGradGuard no_grad;
  feature_mean_.at(s).copy_(mean);
  feature_std_.at(s).copy_(std);
}

torch::Tensor SemanticFusionNetImpl::confidence(size_t s, const SensorTensors& sensor) {
  const torch::Tensor& count = sensor.count;
  const torch::Tensor idx = (count > 0).flatten().nonzero().squeeze(1);
  const torch::Tensor x = rawInputs(sensor);
  const torch::Tensor z = (x - feature_mean_.at(s)) / feature_std_.at(s);
  torch::Tensor c = confidence_.at(s)->forward(z);
  if (!config_.depth_sigma.empty()) {
    // The learned correction of the inverse-variance prior at the mean measured depth.
    const core::DepthSigmaPolynomial& p = config_.depth_sigma.at(s);
    const torch::Tensor depth = sensor.features.select(1, core::kMeasuredDepthFeatures.first).flatten().index({idx})
                                    .clamp_min(1e-3).to(torch::kFloat64);
    const torch::Tensor sigma = p[0] + depth * (p[1] + depth * p[2]);
    c = c * (core::kReferenceDepthSigmaM / sigma).square().to(c.scalar_type());
  }
  return torch::zeros({count.numel()}, c.options()).index_put({idx}, c).view(count.sizes());
}

torch::Tensor SemanticFusionNetImpl::fuse(const std::vector<SensorTensors>& sensors,
                                          std::vector<torch::Tensor>* confidences) {
  if (sensors.size() != config_.sensors.size())
    throw std::invalid_argument("model expects " + std::to_string(config_.sensors.size()) +
                                " sensors, got " + std::to_string(sensors.size()));
  if (confidences) confidences->clear();
  // Learned: the paper's weighted average Σ_s c_s ∘ f_s / Σ_s c_s (eq. 1); standard: the mean
  // over the observing sensors, i.e. c_s ≡ 1 on observed voxels. So a learned model starts as
  // standard fusion, and confidences re-weight sensors without shrinking the data term
  // (docs/model.md and docs/results.md compare this with dividing by the sensor count).
  // Where every observing confidence is 0 the voxel gets no data (f → 0 continuously).
  // Hand-crafted weights (SensorTensors::weight) replace the indicator of standard fusion.
  const bool learned = config_.fusion == SensorFusion::kLearned;
  bool weighted = false;
  torch::Tensor f, total;
  for (size_t s = 0; s < sensors.size(); ++s) {
    const SensorTensors& sensor = sensors[s];
    torch::Tensor term = sensor.data_term, weight;
    if (learned) {
      if (sensor.weight.defined())
        throw std::invalid_argument("a learned-confidence model computes its own sensor weights");
      weight = confidence(s, sensor);
      if (confidences) confidences->push_back(weight);
      term = weight * term;
    } else if (sensor.weight.defined()) {
      weighted = true;
      weight = sensor.weight.to(term.scalar_type());
      term = weight * term;
    } else {
      weight = (sensor.count > 0).to(term.scalar_type());
    }
    f = f.defined() ? f + term : term;
    total = total.defined() ? total + weight : weight;
  }
  // Unobserved voxels have total 0 (and f 0): any positive floor keeps them at f = 0.
  return f / total.clamp_min(learned ? kMinTotalConfidence : weighted ? 1e-12 : 1.0);
}

void SemanticFusionNetImpl::setStandardSensors(const std::vector<std::string>& sensors) {
  if (config_.fusion != SensorFusion::kStandard)
    throw std::invalid_argument("only a standard-fusion model can change its sensors");
  ModelConfig c = config_;
  c.sensors = sensors;
  c.validate();
  config_ = c;
}

torch::Tensor SemanticFusionNetImpl::logits(const torch::Tensor& f) {
  return net_->logits(net_->solveFinest(f));
}

}  // namespace semfuse::nn::internal
