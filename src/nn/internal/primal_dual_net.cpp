#include "nn/internal/primal_dual_net.h"

#include "nn/internal/fused_solve.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace semfuse::nn::internal {
namespace F = torch::nn::functional;

namespace {

constexpr int64_t kEncoderKernel = 5;  // R's conv5³ (docs/method.md §5)
constexpr int64_t kRegKernel = 2;      // W's 2×2×2 kernels
constexpr double kRegInitStd = 0.001;  // W ~ N(0, 0.001²)
constexpr double kEncInitStd = 0.01;   // R ~ N(0, 0.01²); R′ uses 0.01·s

void fail(const char* function, const std::string& msg) {
  throw std::invalid_argument(std::string(function) + ": " + msg);
}

/// Spatial size of a tensor as "D×H×W".
std::string describeDims(const torch::Tensor& t) {
  std::string s;
  for (int64_t d = 2; d < t.dim(); ++d) s += (d > 2 ? "x" : "") + std::to_string(t.size(d));
  return s;
}

}  // namespace

void PrimalDualNetOptions::validate() const {
  const char* fn = "PrimalDualNetOptions";
  if (num_labels_ < 2) fail(fn, "num_labels must be >= 2, got " + std::to_string(num_labels_));
  if (levels_ < 1 || levels_ > 8)
    fail(fn, "levels must be in [1, 8], got " + std::to_string(levels_));
  if (iterations_ < 0) fail(fn, "iterations must be >= 0, got " + std::to_string(iterations_));
  if (checkpoint_segment_ < 0) fail(fn, "checkpoint_segment must be >= 0");
  if (!(sigma_ > 0) || !(tau_ > 0)) fail(fn, "step sizes sigma and tau must be > 0");
  if (!(softmax_scale_ > 0)) fail(fn, "softmax_scale must be > 0");
}

// ---------------------------------------------------------------------------------------------
ResidualEncoderImpl::ResidualEncoderImpl(int64_t num_labels, double init_std) {
  auto make = [&](const char* name) {
    // padding 2 = TF "SAME" for an odd 5-wide kernel (symmetric).
    auto conv = register_module(
        name, torch::nn::Conv3d(torch::nn::Conv3dOptions(num_labels, num_labels, kEncoderKernel)
                                    .padding(kEncoderKernel / 2)
                                    .bias(true)));
    torch::NoGradGuard no_grad;
    conv->weight.normal_(0.0, init_std);
    conv->bias.zero_();
    return conv;
  };
  conv1_ = make("conv1");
  conv2_ = make("conv2");
  conv3_ = make("conv3");
}

torch::Tensor ResidualEncoderImpl::forward(const torch::Tensor& x) {
  return conv3_(torch::relu(conv2_(torch::relu(conv1_(x)))));
}

// ---------------------------------------------------------------------------------------------
PrimalDualLevelImpl::PrimalDualLevelImpl(int64_t num_labels, bool has_coupling) {
  encoder = register_module("encoder", ResidualEncoder(num_labels, kEncInitStd));
  const std::vector<int64_t> shape{3 * num_labels, num_labels, kRegKernel, kRegKernel, kRegKernel};
  w1 = register_parameter("w1", torch::randn(shape) * kRegInitStd);
  // The coarsest level has no coarser neighbour: W2 would never be used (and never receive a
  // gradient), so it is not created, unlike the reference which allocates it anyway.
  if (has_coupling) w2 = register_parameter("w2", torch::randn(shape) * kRegInitStd);
}

// ---------------------------------------------------------------------------------------------
PrimalDualNetImpl::PrimalDualNetImpl(const PrimalDualNetOptions& options) : options_(options) {
  options_.validate();
  const int64_t K = options_.num_labels();
  for (int64_t l = 0; l < options_.levels(); ++l) {
    levels_.push_back(register_module("level" + std::to_string(l),
                                      PrimalDualLevel(K, l + 1 < options_.levels())));
  }
  decoder_ = register_module("decoder", ResidualEncoder(K, kEncInitStd * options_.softmax_scale()));
}

void PrimalDualNetImpl::checkInput(const torch::Tensor& f, const char* function) const {
  if (!f.defined()) fail(function, "undefined input tensor");
  if (f.dim() != 5) {
    fail(function,
         "expected an NCDHW data term (5 dims), got " + std::to_string(f.dim()) + " dims");
  }
  if (f.size(1) != options_.num_labels()) {
    fail(function, "expected " + std::to_string(options_.num_labels()) + " label channels, got " +
                       std::to_string(f.size(1)));
  }
  if (!f.is_floating_point()) fail(function, "the data term must be a floating-point tensor");
  const int64_t mult = levelMultiple();
  for (int64_t d = 2; d < 5; ++d) {
    if (f.size(d) < mult || f.size(d) % mult != 0) {
      fail(function, "spatial dims " + describeDims(f) + " must be positive multiples of " +
                         std::to_string(mult) + " = 2^(levels-1); pad with padToMultiple");
    }
  }
}

std::vector<torch::Tensor> PrimalDualNetImpl::encode(const torch::Tensor& f) {
  checkInput(f, "PrimalDualNet::encode");
  std::vector<torch::Tensor> f_tilde;
  f_tilde.reserve(levels_.size());
  torch::Tensor a = f;
  for (size_t l = 0; l < levels_.size(); ++l) {
    // The coarser levels encode the pooled *encoded* finer data term, as in the reference.
    if (l > 0) a = F::avg_pool3d(f_tilde[l - 1], F::AvgPool3dFuncOptions(2));
    f_tilde.push_back(a + levels_[l]->encoder->forward(a));
  }
  return f_tilde;
}

PrimalDualState PrimalDualNetImpl::initialState(const std::vector<torch::Tensor>& f_tilde) const {
  const int64_t K = options_.num_labels();
  PrimalDualState s;
  for (const auto& ft : f_tilde) {
    const auto opts = ft.options().requires_grad(false);
    const int64_t n = ft.size(0), d = ft.size(2), h = ft.size(3), w = ft.size(4);
    torch::Tensor u = torch::full({n, K, d, h, w}, 1.0 / double(K), opts);
    s.u.push_back(u);
    s.u_bar.push_back(u);  // tensors are immutable in iterate(): sharing is safe
    s.m.push_back(torch::zeros({n, 3 * K, d, h, w}, opts));
    s.lambda.push_back(torch::zeros({n, 1, d, h, w}, opts));
  }
  return s;
}

// --- operators --------------------------------------------------------------------------------
torch::Tensor PrimalDualNetImpl::applyW1(int64_t level, const torch::Tensor& u) const {
  // TF "SAME" for a 2-wide kernel pads 0 before and 1 after in each of W, H, D.
  return F::conv3d(F::pad(u, F::PadFuncOptions({0, 1, 0, 1, 0, 1})), levels_.at(level)->w1);
}

namespace {
/// Exact adjoint of conv3d(pad_after(u), w) ("SAME" for a 2-wide kernel). Mathematically this is
/// the reference's conv3d_transpose with the same weights: a valid transposed convolution, cropped
/// to the input size (the crop is the adjoint of the zero padding). Written as the equivalent
/// direct convolution of the zero-padded-*before* dual with the spatially flipped kernel, in/out
/// channels swapped, ((Wᵀm)(y) = Σ_d w[d]ᵀ m(y − d)), because LibTorch's CPU conv_transpose3d is
/// much slower than its oneDNN conv3d: a training step takes 2.9 s instead of 5–6 s
/// (docs/model.md). The gradient w.r.t. w flows through the flip and transpose views.
torch::Tensor sameConv2Adjoint(const torch::Tensor& m, const torch::Tensor& w) {
  return F::conv3d(F::pad(m, F::PadFuncOptions({1, 0, 1, 0, 1, 0})),
                   w.flip({2, 3, 4}).transpose(0, 1));
}
}  // namespace

torch::Tensor PrimalDualNetImpl::applyW1T(int64_t level, const torch::Tensor& m) const {
  return sameConv2Adjoint(m, levels_.at(level)->w1);
}

torch::Tensor PrimalDualNetImpl::applyW2(int64_t level, const torch::Tensor& u_coarse) const {
  const auto& w2 = levels_.at(level)->w2;
  if (!w2.defined()) fail("PrimalDualNet::applyW2", "the coarsest level has no W2");
  return F::conv3d(F::pad(u_coarse, F::PadFuncOptions({0, 1, 0, 1, 0, 1})), w2);
}

torch::Tensor PrimalDualNetImpl::applyW2T(int64_t level, const torch::Tensor& m_coarse) const {
  const auto& w2 = levels_.at(level)->w2;
  if (!w2.defined()) fail("PrimalDualNet::applyW2T", "the coarsest level has no W2");
  return sameConv2Adjoint(m_coarse, w2);
}

torch::Tensor PrimalDualNetImpl::applyCross(int64_t level, const torch::Tensor& u_coarse) const {
  return upsample2(applyW2(level, u_coarse));
}

torch::Tensor PrimalDualNetImpl::applyCrossT(int64_t level, const torch::Tensor& m_fine) const {
  return applyW2T(level, upsample2Adjoint(m_fine));
}

// --- the iteration ----------------------------------------------------------------------------
void PrimalDualNetImpl::iterate(PrimalDualState& s, const std::vector<torch::Tensor>& f_tilde) {
  const int64_t L = options_.levels();
  const double sigma = options_.sigma(), tau = options_.tau();
  auto dualStep = [&](int64_t l) {
    // docs/method.md §5 step 1: m_ℓ ← Π(m_ℓ + σ[W1_ℓ ū_ℓ + Up(W2_ℓ ū_{ℓ+1})]); no coupling at ℓ = L−1.
    torch::Tensor grad = applyW1(l, s.u_bar[l]);
    if (l + 1 < L) grad = grad + applyCross(l, s.u_bar[l + 1]);
    s.m[l] = projectUnitBalls(s.m[l] + sigma * grad);
    // Step 2: λ_ℓ ← λ_ℓ + σ(Σ_k ū_ℓ,k − 1) (multiplier of the simplex equality constraint).
    s.lambda[l] = s.lambda[l] + sigma * (s.u_bar[l].sum(1, /*keepdim=*/true) - 1.0);
  };
  auto primalStep = [&](int64_t l, const torch::Tensor& div) {
    // Steps 3–4: u_ℓ ← clip₀¹(u_ℓ − τ[f̃_ℓ + λ_ℓ + div]); ū_ℓ ← 2u_ℓ − u_ℓ(previous).
    const torch::Tensor u_prev = s.u[l];
    s.u[l] = torch::clamp(u_prev - tau * (f_tilde[l] + s.lambda[l] + div), 0.0, 1.0);
    s.u_bar[l] = 2.0 * s.u[l] - u_prev;
  };

  if (!options_.exact_adjoint()) {
    // The reference's sweep (Cherabier et al. 2018, reference primal_dual.py): levels from
    // coarsest to finest, all four steps per level, so level ℓ's dual step already sees the
    // coarser ū_{ℓ+1} of this iteration. Its primal cross-level term is Up(W2_ℓᵀ m_{ℓ+1}): the
    // transpose of W2_ℓ applied to the *coarse* dual m_{ℓ+1}, then upsampled. That is not the
    // adjoint of step 1's Up(W2_ℓ ·) (which maps level ℓ+1 to level ℓ's dual), but it is what the
    // published weights were trained with, so it is the default.
    for (int64_t l = L - 1; l >= 0; --l) {
      dualStep(l);
      torch::Tensor div = applyW1T(l, s.m[l]);
      if (l + 1 < L) div = div + upsample2(applyW2T(l, s.m[l + 1]));
      primalStep(l, div);
    }
    return;
  }
  // Exact adjoint: Chambolle–Pock (2011, Alg. 1 with θ = 1) on the stacked energy
  // Σ_ℓ Σ_x ‖W1_ℓ u_ℓ + Up(W2_ℓ u_{ℓ+1})‖ + ⟨f̃_ℓ, u_ℓ⟩. All dual steps use ū of the previous
  // iteration, then every primal step uses Kᵀm: level ℓ's primal gets W1_ℓᵀ m_ℓ plus, from the
  // finer level's coupling term, C_{ℓ−1}ᵀ m_{ℓ−1} = W2_{ℓ−1}ᵀ Upᵀ m_{ℓ−1}. This converges when
  // στ‖K‖² < 1; for L = 1 both modes are the same iteration.
  for (int64_t l = L - 1; l >= 0; --l) dualStep(l);
  for (int64_t l = L - 1; l >= 0; --l) {
    torch::Tensor div = applyW1T(l, s.m[l]);
    if (l > 0) div = div + applyCrossT(l - 1, s.m[l - 1]);
    primalStep(l, div);
  }
}

torch::Tensor PrimalDualNetImpl::logits(const torch::Tensor& u0) {
  return options_.softmax_scale() * u0 + decoder_->forward(u0);
}

torch::Tensor PrimalDualNetImpl::decode(const torch::Tensor& u0) {
  return torch::softmax(logits(u0), /*dim=*/1);
}

namespace {

/// Packs a state and the encoded data terms as [u, ū, m, λ, f̃] (L tensors each).
std::vector<torch::Tensor> packState(const PrimalDualState& s,
                                     const std::vector<torch::Tensor>& f_tilde) {
  std::vector<torch::Tensor> v;
  for (const auto* part : {&s.u, &s.u_bar, &s.m, &s.lambda, &f_tilde}) {
    v.insert(v.end(), part->begin(), part->end());
  }
  return v;
}

PrimalDualState unpackState(const std::vector<torch::Tensor>& v, int64_t L) {
  PrimalDualState s;
  auto part = [&](int64_t k) {
    return std::vector<torch::Tensor>(v.begin() + k * L, v.begin() + (k + 1) * L);
  };
  s.u = part(0);
  s.u_bar = part(1);
  s.m = part(2);
  s.lambda = part(3);
  return s;
}

/// A segment of iterations as one autograd node (the C++ counterpart of torch.utils.checkpoint):
/// inputs are the state, the encoded data terms and the W parameters; forward runs without a
/// graph and saves only its inputs; backward recomputes the segment with a graph and
/// differentiates it. Parameters enter as inputs so that the engine routes their gradients.
struct CheckpointedSegment : public torch::autograd::Function<CheckpointedSegment> {
  static torch::autograd::variable_list forward(torch::autograd::AutogradContext* ctx,
                                                PrimalDualNetImpl* net, int64_t n,
                                                int64_t num_state, at::TensorList inputs) {
    // A raw pointer (saved_data holds IValues only): the module must outlive backward(), as it
    // does in training, where the graph also references its parameters.
    ctx->saved_data["net"] = reinterpret_cast<int64_t>(net);
    ctx->saved_data["n"] = n;
    ctx->saved_data["num_state"] = num_state;
    ctx->save_for_backward(inputs.vec());
    const int64_t L = net->options().levels();
    std::vector<torch::Tensor> state_in(inputs.begin(), inputs.begin() + num_state);
    PrimalDualState s = unpackState(state_in, L);
    const std::vector<torch::Tensor> f_tilde(inputs.begin() + 4 * L, inputs.begin() + 5 * L);
    for (int64_t i = 0; i < n; ++i) net->iterate(s, f_tilde);
    std::vector<torch::Tensor> out = packState(s, {});
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    auto* net = reinterpret_cast<PrimalDualNetImpl*>(ctx->saved_data["net"].toInt());
    const int64_t n = ctx->saved_data["n"].toInt();
    const int64_t L = net->options().levels();
    const torch::autograd::variable_list saved = ctx->get_saved_variables();
    const int64_t num_data = 5 * L;  // state and f̃; the rest are the W parameters
    torch::AutoGradMode enable_grad(true);
    std::vector<torch::Tensor> targets;  // what to differentiate w.r.t., per input position
    std::vector<int64_t> target_pos;
    std::vector<torch::Tensor> data(saved.begin(), saved.begin() + num_data);
    for (int64_t i = 0; i < num_data; ++i) {
      if (!saved[i].requires_grad()) continue;
      data[i] = saved[i].detach().requires_grad_(true);
      targets.push_back(data[i]);
      target_pos.push_back(i);
    }
    for (int64_t i = num_data; i < static_cast<int64_t>(saved.size()); ++i) {
      if (!saved[i].requires_grad()) continue;
      targets.push_back(saved[i]);  // the module's own parameter: recomputation uses it
      target_pos.push_back(i);
    }
    PrimalDualState s =
        unpackState(std::vector<torch::Tensor>(data.begin(), data.begin() + 4 * L), L);
    const std::vector<torch::Tensor> f_tilde(data.begin() + 4 * L, data.end());
    for (int64_t i = 0; i < n; ++i) net->iterate(s, f_tilde);
    const std::vector<torch::Tensor> out = packState(s, {});
    std::vector<torch::Tensor> outs, grads_in;
    for (size_t i = 0; i < out.size(); ++i) {
      if (grad_out[i].defined() && out[i].requires_grad()) {
        outs.push_back(out[i]);
        grads_in.push_back(grad_out[i]);
      }
    }
    // Gradients: none for (net, n, num_state), then one per tensor input.
    torch::autograd::variable_list result(3 + saved.size());
    if (outs.empty() || targets.empty()) return result;
    const auto grads = torch::autograd::grad(outs, targets, grads_in, /*retain_graph=*/false,
                                             /*create_graph=*/false, /*allow_unused=*/true);
    for (size_t j = 0; j < targets.size(); ++j) result[3 + target_pos[j]] = grads[j];
    return result;
  }
};

}  // namespace

void PrimalDualNetImpl::iterateCheckpointed(PrimalDualState& s,
                                            const std::vector<torch::Tensor>& f_tilde, int64_t n) {
  const int64_t L = options_.levels();
  std::vector<torch::Tensor> inputs = packState(s, f_tilde);
  for (const auto& level : levels_) {
    inputs.push_back(level->w1);
    if (level->w2.defined()) inputs.push_back(level->w2);
  }
  const torch::autograd::variable_list out =
      CheckpointedSegment::apply(this, n, int64_t(4 * L), at::TensorList(inputs));
  s = unpackState(out, L);
}

PrimalDualState PrimalDualNetImpl::solve(const torch::Tensor& f) {
  checkInput(f, "PrimalDualNet::solve");
  const std::vector<torch::Tensor> f_tilde = encode(f);
  PrimalDualState s = initialState(f_tilde);
  const int64_t seg = options_.checkpoint_segment();
  if (seg > 0 && torch::GradMode::is_enabled()) {
    for (int64_t i = 0; i < options_.iterations(); i += seg) {
      iterateCheckpointed(s, f_tilde, std::min(seg, options_.iterations() - i));
    }
    return s;
  }
  for (int64_t i = 0; i < options_.iterations(); ++i) iterate(s, f_tilde);
  return s;
}

torch::Tensor PrimalDualNetImpl::solveFinest(const torch::Tensor& f) {
  checkInput(f, "PrimalDualNet::solveFinest");
  if (!fusedSolveSupports(*this, f)) return solve(f).u[0];
  return fusedSolve(*this, encode(f));
}

torch::Tensor PrimalDualNetImpl::forward(const torch::Tensor& f) {
  checkInput(f, "PrimalDualNet::forward");
  return decode(solveFinest(f));
}

// --- helpers ----------------------------------------------------------------------------------
torch::Tensor upsample2(const torch::Tensor& x) {
  return F::interpolate(x,
                        F::InterpolateFuncOptions()
                            .size(std::vector<int64_t>{2 * x.size(2), 2 * x.size(3), 2 * x.size(4)})
                            .mode(torch::kNearest));
}

torch::Tensor upsample2Adjoint(const torch::Tensor& x) {
  return F::avg_pool3d(x, F::AvgPool3dFuncOptions(2)) * 8.0;
}

torch::Tensor projectUnitBalls(const torch::Tensor& m) {
  const int64_t n = m.size(0), c = m.size(1);
  const torch::Tensor v = m.reshape({n, c / 3, 3, m.size(2), m.size(3), m.size(4)});
  // v / max(‖v‖, 1) written as v · rsqrt(max(x² + y² + z², 1)): an explicit sum of squares over
  // the three components is ~20× faster on CPU than Tensor::norm(2, dim) here (and ~1.5× faster
  // than (v·v).sum(dim)), and clamping *before* the root keeps the backward finite at v = 0
  // (sqrt'(0) = ∞ would turn the clamp's zero gradient into NaN).
  const torch::Tensor x = v.select(2, 0), y = v.select(2, 1), z = v.select(2, 2);
  const torch::Tensor inv_scale = (x * x + y * y + z * z).clamp_min(1.0).rsqrt().unsqueeze(2);
  return (v * inv_scale).reshape(m.sizes());
}

torch::Tensor padToMultiple(const torch::Tensor& x, int64_t multiple) {
  if (x.dim() != 5) fail("padToMultiple", "expected an NCDHW tensor");
  if (multiple < 1) fail("padToMultiple", "multiple must be >= 1");
  auto extra = [&](int64_t d) { return (multiple - x.size(d) % multiple) % multiple; };
  return F::pad(x, F::PadFuncOptions({0, extra(4), 0, extra(3), 0, extra(2)}));
}

torch::Tensor volumeToTensor(const std::vector<float>& data, int64_t nx, int64_t ny, int64_t nz,
                             int64_t num_labels) {
  if (nx < 1 || ny < 1 || nz < 1 || num_labels < 1 ||
      static_cast<int64_t>(data.size()) != nx * ny * nz * num_labels) {
    fail("volumeToTensor", "data size " + std::to_string(data.size()) + " does not match " +
                               std::to_string(nx) + "x" + std::to_string(ny) + "x" +
                               std::to_string(nz) + "x" + std::to_string(num_labels));
  }
  const torch::Tensor t = torch::from_blob(const_cast<float*>(data.data()),
                                           {1, nz, ny, nx, num_labels}, torch::kFloat32);
  // clone, not contiguous(): for one channel the permuted view is already contiguous and would
  // alias `data`, which the caller may free (the trainer keeps tensors, not the volumes).
  return t.permute({0, 4, 1, 2, 3}).clone(torch::MemoryFormat::Contiguous);
}

std::vector<float> tensorToVolume(const torch::Tensor& t) {
  if (t.dim() != 5 || t.size(0) != 1) fail("tensorToVolume", "expected a [1, K, D, H, W] tensor");
  const torch::Tensor v =
      t.detach().to(torch::kCPU, torch::kFloat32).permute({0, 2, 3, 4, 1}).contiguous();
  return std::vector<float>(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
}

int64_t countParameters(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace semfuse::nn::internal
