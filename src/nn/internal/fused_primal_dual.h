#pragma once
/// @file Inference-only primal-dual iterations on fused CPU kernels: the same multi-level
/// iteration as PrimalDualNetImpl::iterate (both adjoint modes), without autograd and without
/// materialising the convolution outputs. Internal (includes LibTorch).
///
/// Why: the operator-by-operator iteration runs ~30 LibTorch ops per level, each a full pass over
/// volumes of 12–36 floats per voxel; on a whole scene (10⁷ voxels) every pass goes to main
/// memory and the loop is memory-bound. Here each level's dual step is one pass (the 2×2×2
/// convolution W1 ū of a few voxels is accumulated in registers and immediately followed by the
/// cross-level term, the unit-ball projection and the λ step) and so is its primal step (W1ᵀ m,
/// the cross-level term, clip and over-relaxation); the only other traffic is the 1/8-sized
/// coarse-grid W2 terms. docs/benchmarks.md has the figures.

#include "nn/internal/primal_dual_net.h"

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace semfuse::nn::internal {

/// The state of PrimalDualNet's iteration for one volume (batch 1), in channels-last buffers
/// with a one-voxel zero halo, updated in place by iterate(). The weights are copied (packed) at
/// construction: the solver does not track later changes of the network.
class FusedPrimalDual {
 public:
  /// Starts from PrimalDualNetImpl::initialState for the encoded data terms `f_tilde` (one
  /// [1, K, D_ℓ, H_ℓ, W_ℓ] tensor per level, as returned by encode). Throws std::invalid_argument
  /// for a batch other than 1 or shapes that do not match the network.
  FusedPrimalDual(const PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde);

  /// Whether the kernels cover K labels (K ≤ 32; larger label sets use PrimalDualNetImpl).
  static bool supports(int64_t num_labels);

  /// One multi-level iteration (PrimalDualNetImpl::iterate).
  void iterate();

  /// The finest primal u₀ as a [1, K, D, H, W] float tensor.
  torch::Tensor finestPrimal() const;
  /// Any level's primal, dual ([1, 3K, …]) or λ ([1, 1, …]) as NCDHW float tensors (for tests).
  torch::Tensor primal(int64_t level) const;
  torch::Tensor dual(int64_t level) const;
  torch::Tensor multiplier(int64_t level) const;

 private:
  /// One level's variables. Voxel (z, y, x) of the padded buffers is at ((z+1)·sy + y+1)·sx + x+1.
  struct Level {
    int64_t nz = 0, ny = 0, nx = 0;  // interior size
    int64_t sy = 0, sx = 0;          // padded row and slice strides (in voxels): ny+2, nx+2
    std::vector<float> u, u_bar;     // padded, K floats per voxel
    std::vector<float> m;            // padded, 3K floats per voxel (label k, component c at 3k+c)
    std::vector<float> lambda;       // unpadded, one float per voxel
    std::vector<float> f;            // unpadded, K floats per voxel: the encoded data term
    std::vector<float> w1, w1t;      // W1 packed for the dual (forward) and primal (adjoint) kernel
    std::vector<float> w2, w2t;      // W2 likewise (empty at the coarsest level)
    int64_t padded(int64_t z, int64_t y, int64_t x) const { return ((z + 1) * sy + y + 1) * sx + x + 1; }
    int64_t voxels() const { return nz * ny * nx; }
  };

  void dualStep(int64_t l);
  void primalStep(int64_t l);
  /// coupling_dual_ ← W2_l ū_{l+1} on level l+1's grid (unpadded, dual-kernel width per voxel).
  void coarseDualCoupling(int64_t l);
  /// coupling_primal_ ← level l+1's grid: W2_lᵀ m_{l+1} (reference mode), or level l's grid:
  /// W2_{l−1}ᵀ Upᵀ m_{l−1} (exact adjoint) — see primalStep.
  void coarsePrimalCoupling(int64_t l);
  torch::Tensor toTensor(const Level& lv, const std::vector<float>& data, int64_t channels,
                         bool padded) const;

  int64_t K_;
  bool exact_adjoint_;
  float sigma_, tau_;
  std::vector<Level> levels_;
  std::vector<float> coupling_dual_, coupling_primal_;  // scratch, see the coupling functions
  std::vector<float> block_sum_;                        // exact adjoint: Upᵀ m, padded
};

}  // namespace semfuse::nn::internal
