#pragma once
/// @file The unrolled primal-dual solve as one autograd node on the fused kernels: forward runs
/// BasicFusedPrimalDual per batch element keeping a checkpoint every `checkpoint_segment`
/// iterations; backward recomputes each segment and runs the hand-written reverse pass. Internal
/// (includes LibTorch).

#include <torch/torch.h>

#include <vector>

namespace semfuse::nn::internal {

class PrimalDualNetImpl;

/// Whether fusedSolve covers this network and data term: a CPU float or double tensor and
/// K ≤ 32 labels.
bool fusedSolveSupports(const PrimalDualNetImpl& net, const torch::Tensor& f_tilde0);

/// u₀ after the network's iterations from its initial state, for the encoded data terms
/// `f_tilde` ([N, K, D_ℓ, H_ℓ, W_ℓ] per level), differentiable with respect to f̃ and every
/// level's W1 and W2 (the same values and gradients as PrimalDualNetImpl::solve, to rounding).
/// The module must outlive the backward pass.
torch::Tensor fusedSolve(PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde);

}  // namespace semfuse::nn::internal
