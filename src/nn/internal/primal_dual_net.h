#pragma once
/// @file The learned multi-level primal-dual reconstruction network of Cherabier et al., "Learning
/// Priors for Semantic 3D Reconstruction" (ECCV 2018), as specified in docs/method.md §5. Internal:
/// this header includes LibTorch; the public nn headers hide it behind a pimpl (docs/architecture.md).
///
/// Tensors are NCDHW: N = batch, C = labels K (or 3K for a dual), D = z, H = y, W = x. Our grids
/// store x fastest, so a core volume laid out [z][y][x][K] becomes [1, K, nz, ny, nx] after a
/// permute (volumeToTensor / tensorToVolume).

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace semfuse::nn::internal {

/// Hyper-parameters of PrimalDualNet; the defaults are the reference network's (docs/method.md §5).
struct PrimalDualNetOptions {
  explicit PrimalDualNetOptions(int64_t num_labels) : num_labels_(num_labels) {}
  /// Throws std::invalid_argument for K < 2, L < 1, N < 0 or non-positive step sizes / scale.
  void validate() const;
  // (TORCH_ARG leaves the members private and adds public getters/chainable setters.)
  /// K, the number of labels (semantic classes plus free space).
  TORCH_ARG(int64_t, num_labels);
  /// L, the number of grid levels; input dims must be divisible by 2^(L−1).
  TORCH_ARG(int64_t, levels) = 3;
  /// N, the number of unrolled iterations (weights are shared across iterations).
  TORCH_ARG(int64_t, iterations) = 50;
  /// Dual step size σ (fixed, not learned).
  TORCH_ARG(double, sigma) = 0.2;
  /// Primal step size τ (fixed, not learned).
  TORCH_ARG(double, tau) = 0.2;
  /// Softmax scale s of the output decoding p = softmax(s·u₀ + R′(u₀)).
  TORCH_ARG(double, softmax_scale) = 10.0;
  /// false (default): the reference's cross-level term in the primal step, Up(W2_ℓᵀ m_{ℓ+1}),
  /// and its coarse-to-fine Gauss–Seidel sweep. true: the exact adjoint W2_{ℓ−1}ᵀ Upᵀ m_{ℓ−1}
  /// and a textbook (Jacobi) Chambolle–Pock iteration on the stacked multi-level energy. See
  /// PrimalDualNetImpl::iterate and docs/model.md.
  TORCH_ARG(bool, exact_adjoint) = false;
  /// Gradient checkpointing: 0 (default) keeps the autograd graph of all iterations; n > 0 keeps
  /// only the state every n iterations and recomputes each segment of n iterations during the
  /// backward pass (same gradients, ~one forward more of compute, far less memory). The module
  /// must then outlive the backward pass.
  TORCH_ARG(int64_t, checkpoint_segment) = 0;
};

/// The primal-dual variables of every level ℓ = 0 (finest) .. L−1 (coarsest).
struct PrimalDualState {
  std::vector<torch::Tensor> u;       ///< primal, [N, K, D_ℓ, H_ℓ, W_ℓ], in [0,1]
  std::vector<torch::Tensor> u_bar;   ///< over-relaxed primal ū, same shape as u
  std::vector<torch::Tensor> m;       ///< dual, [N, 3K, ...]; channel 3k + c is label k, comp. c
  std::vector<torch::Tensor> lambda;  ///< simplex multiplier λ, [N, 1, D_ℓ, H_ℓ, W_ℓ]
};

/// R: conv5³(K→K) → ReLU → conv5³ → ReLU → conv5³, "SAME" (symmetric) padding 2, used as a
/// residual R(x) added to its input (data encoding R_ℓ, output decoding R′; docs/method.md §5).
class ResidualEncoderImpl : public torch::nn::Module {
 public:
  /// Weights ~ N(0, init_std²), biases 0.
  ResidualEncoderImpl(int64_t num_labels, double init_std);
  /// The residual R(x) (not x + R(x)).
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv3d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
};
TORCH_MODULE(ResidualEncoder);

/// The learned parts of one level ℓ: data encoding R_ℓ, regulariser kernels W1_ℓ and (except at
/// the coarsest level, where the coupling is dropped) W2_ℓ; each 2×2×2, K → 3K, no bias.
class PrimalDualLevelImpl : public torch::nn::Module {
 public:
  PrimalDualLevelImpl(int64_t num_labels, bool has_coupling);

  ResidualEncoder encoder{nullptr};
  torch::Tensor w1;  ///< [3K, K, 2, 2, 2], init N(0, 0.001²)
  torch::Tensor w2;  ///< same; undefined at the coarsest level
};
TORCH_MODULE(PrimalDualLevel);

/// Unrolled multi-level Chambolle–Pock solver of min_u Σ_x ‖(W u)(x)‖₂ + ⟨f̃, u⟩ on the label
/// simplex, with learned W, data encoding and output decoding (docs/method.md §5). Children are
/// registered once as "level0".."level{L−1}" and "decoder"; forward() loops the iterations.
class PrimalDualNetImpl : public torch::nn::Module {
 public:
  explicit PrimalDualNetImpl(const PrimalDualNetOptions& options);

  /// Label probabilities p = softmax(s·u₀ + R′(u₀)) over dim 1 for the data term f
  /// [N, K, D, H, W] (float or double, negative = evidence for a label). Throws
  /// std::invalid_argument for a wrong rank or channel count or dims not divisible by
  /// 2^(L−1) (padToLevelMultiple pads them).
  torch::Tensor forward(const torch::Tensor& f);

  /// Runs encode, initialState and `iterations` iterations on the LibTorch operators (autograd
  /// differentiates them op by op); returns the final state. Same input checks as forward.
  PrimalDualState solve(const torch::Tensor& f);
  /// u₀ of solve(f), on the fused kernels with their hand-written reverse pass where they apply
  /// (CPU, K ≤ 32: fusedSolve), else solve(f).u[0]. What forward and training run.
  torch::Tensor solveFinest(const torch::Tensor& f);

  /// The encoded data terms f̃_ℓ, ℓ = 0..L−1: f̃₀ = f + R₀(f), f̃_ℓ = A + R_ℓ(A) with
  /// A = avgpool₂(f̃_{ℓ−1}).
  std::vector<torch::Tensor> encode(const torch::Tensor& f);
  /// u = ū = 1/K, m = 0, λ = 0 on every level, shaped after the encoded data terms.
  PrimalDualState initialState(const std::vector<torch::Tensor>& f_tilde) const;
  /// One multi-level iteration in place (docs/method.md §5 steps 1–4 on every level).
  void iterate(PrimalDualState& state, const std::vector<torch::Tensor>& f_tilde);
  /// `n` iterations as one checkpointed autograd node: run without a graph, recomputed with one
  /// in the backward pass (used by solve when checkpoint_segment > 0 and grad mode is on).
  void iterateCheckpointed(PrimalDualState& state, const std::vector<torch::Tensor>& f_tilde,
                           int64_t n);
  /// The decoded probabilities softmax(logits(u₀)).
  torch::Tensor decode(const torch::Tensor& u0);
  /// The decoder's logits s·u₀ + R′(u₀) (the loss takes their log-softmax).
  torch::Tensor logits(const torch::Tensor& u0);

  /// The linear operators of the energy, exposed for tests (adjointness) and diagnostics.
  /// W1_ℓ u: 2×2×2 cross-correlation with TF "SAME" padding (zero pad 0 before, 1 after).
  torch::Tensor applyW1(int64_t level, const torch::Tensor& u) const;
  /// W1_ℓᵀ m, the exact adjoint of applyW1: the transposed convolution with the same weights
  /// (computed as a convolution with the flipped kernel, see sameConv2Adjoint).
  torch::Tensor applyW1T(int64_t level, const torch::Tensor& m) const;
  /// W2_ℓ applied on level ℓ+1's grid (no upsampling).
  torch::Tensor applyW2(int64_t level, const torch::Tensor& u_coarse) const;
  /// W2_ℓᵀ on level ℓ+1's grid, the exact adjoint of applyW2.
  torch::Tensor applyW2T(int64_t level, const torch::Tensor& m_coarse) const;
  /// The cross-level operator C_ℓ u_{ℓ+1} = Up(W2_ℓ u_{ℓ+1}) of the dual step (level ℓ's grid).
  torch::Tensor applyCross(int64_t level, const torch::Tensor& u_coarse) const;
  /// Its exact adjoint C_ℓᵀ m_ℓ = W2_ℓᵀ(Upᵀ m_ℓ), Upᵀ = sum over 2×2×2 blocks (level ℓ+1's grid).
  torch::Tensor applyCrossT(int64_t level, const torch::Tensor& m_fine) const;

  const PrimalDualNetOptions& options() const { return options_; }
  /// 2^(L−1): every input dim must be a multiple of it.
  int64_t levelMultiple() const { return int64_t(1) << (options_.levels() - 1); }
  PrimalDualLevel& level(int64_t l) { return levels_.at(static_cast<size_t>(l)); }
  ResidualEncoder& decoder() { return decoder_; }

 private:
  void checkInput(const torch::Tensor& f, const char* function) const;

  PrimalDualNetOptions options_;
  std::vector<PrimalDualLevel> levels_;
  ResidualEncoder decoder_{nullptr};
};
TORCH_MODULE(PrimalDualNet);

/// Nearest-neighbour ×2 upsampling of an NCDHW tensor (Up in docs/method.md §5).
torch::Tensor upsample2(const torch::Tensor& x);
/// Upᵀ: the sum over each 2×2×2 block (the exact adjoint of upsample2).
torch::Tensor upsample2Adjoint(const torch::Tensor& x);
/// Π: rescales each label's 3-vector of a dual [N, 3K, ...] to Euclidean norm ≤ 1.
torch::Tensor projectUnitBalls(const torch::Tensor& m);

/// Zero-pads (zero = unobserved data term) the spatial dims of an NCDHW tensor at their end up to
/// the next multiple of `multiple`; crop the output back with `.slice`.
torch::Tensor padToMultiple(const torch::Tensor& x, int64_t multiple);

/// A core volume stored [z][y][x][K] (x fastest, label fastest of all) as a [1, K, nz, ny, nx]
/// float tensor (copied). Throws std::invalid_argument when data.size() != nx·ny·nz·K.
torch::Tensor volumeToTensor(const std::vector<float>& data, int64_t nx, int64_t ny, int64_t nz,
                             int64_t num_labels);
/// The inverse of volumeToTensor for a [1, K, nz, ny, nx] tensor.
std::vector<float> tensorToVolume(const torch::Tensor& t);

/// Number of trainable parameters of a module.
int64_t countParameters(const torch::nn::Module& module);

}  // namespace semfuse::nn::internal
