#pragma once
/// @file The primal-dual iterations on fused CPU kernels: the same multi-level iteration as
/// PrimalDualNetImpl::iterate (both adjoint modes), without autograd and without materialising
/// the convolution outputs, plus its hand-written reverse pass for training. Internal (includes
/// LibTorch).
///
/// Why: the operator-by-operator iteration runs ~30 LibTorch ops per level, each a full pass over
/// volumes of 12–36 floats per voxel; on a whole scene (10⁷ voxels) every pass goes to main
/// memory and the loop is memory-bound, and in training autograd keeps every op's output. Here
/// each level's dual step is one pass (the 2×2×2 convolution W1 ū of a few voxels is accumulated
/// in registers and immediately followed by the cross-level term, the unit-ball projection and
/// the λ step) and so is its primal step (W1ᵀ m, the cross-level term, clip and
/// over-relaxation); the only other traffic is the 1/8-sized coarse-grid W2 terms. The reverse
/// pass (fused_primal_dual_reverse.cpp) runs the adjoint of each step with the same kernels and
/// the weight gradients as one matrix product per tap. docs/benchmarks.md has the figures.

#include "nn/internal/primal_dual_net.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

namespace semfuse::nn::internal {

/// The state of PrimalDualNet's iteration for one volume (batch 1), in channels-last buffers
/// with a one-voxel zero halo, updated in place by iterate(). T is float (inference and
/// training) or double (the gradient checks). The weights are copied (packed) at construction:
/// the solver does not track later changes of the network.
template <typename T>
class BasicFusedPrimalDual {
 public:
  /// Starts from PrimalDualNetImpl::initialState for the encoded data terms `f_tilde` (one
  /// [1, K, D_ℓ, H_ℓ, W_ℓ] tensor per level, as returned by encode). Throws std::invalid_argument
  /// for a batch other than 1 or shapes that do not match the network.
  BasicFusedPrimalDual(const PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde);

  /// Whether the kernels cover K labels (K ≤ 32; larger label sets use PrimalDualNetImpl).
  static bool supports(int64_t num_labels);

  /// Threads of every step's kernels (default: LibTorch's intra-op count). A batch solved
  /// element by element in parallel gives each element's solver one.
  void setThreads(int threads) { threads_ = std::max(1, threads); }

  /// One multi-level iteration (PrimalDualNetImpl::iterate).
  void iterate();

  /// The finest primal u₀ as a [1, K, D, H, W] tensor of T.
  torch::Tensor finestPrimal() const;
  /// Any level's primal, dual ([1, 3K, …]) or λ ([1, 1, …]) as NCDHW tensors (for tests).
  torch::Tensor primal(int64_t level) const;
  torch::Tensor dual(int64_t level) const;
  torch::Tensor multiplier(int64_t level) const;

  // --- training: checkpoints and the reverse pass (fused_primal_dual_reverse.cpp) ---

  /// The iterations of one segment as the reverse pass reads them: every state (n + 1) and the
  /// projection's factors of every iteration (n).
  struct Segment;
  /// What backward() needs of a run: the state before each segment but the last, as flat
  /// tensors (the checkpoints each such segment is recomputed from), and the last segment
  /// itself, kept as the run went, so that it is never recomputed. The last segment's buffers
  /// return to a pool when the record is destroyed (fresh ones would be page-faulted in on
  /// every training step).
  struct Record {
    std::vector<torch::Tensor> checkpoints;
    std::shared_ptr<const Segment> last;
  };
  /// `iterations` iterations from the current state, in segments of `segment`.
  Record run(int64_t iterations, int64_t segment);

  /// The gradients of ⟨grad_u0, u₀⟩, u₀ the finest primal after the run that produced
  /// `record`, with respect to the encoded data terms and the regulariser kernels.
  struct Gradients {
    std::vector<torch::Tensor> f_tilde;  ///< per level, [1, K, D_ℓ, H_ℓ, W_ℓ]
    std::vector<torch::Tensor> w1, w2;   ///< per level, [3K, K, 2, 2, 2]; w2 undefined at the coarsest
  };
  /// Runs the adjoint of the last segment's iterations backwards, then of each earlier segment,
  /// recomputed from its checkpoint keeping every iteration's state. `record` is not changed
  /// (a graph kept for a second backward pass reads it again). Leaves the solver in an
  /// unspecified state.
  Gradients backward(const Record& record, int64_t iterations, int64_t segment, const torch::Tensor& grad_u0);

 private:
  /// One level's variables. Voxel (z, y, x) of the padded buffers is at ((z+1)·sy + y+1)·sx + x+1.
  struct Level {
    int64_t nz = 0, ny = 0, nx = 0;  // interior size
    int64_t sy = 0, sx = 0;          // padded row and slice strides (in voxels): ny+2, nx+2
    std::vector<T> u, u_bar;         // padded, K values per voxel
    std::vector<T> m;                // padded, 3K values per voxel (label k, component c at 3k+c)
    std::vector<T> lambda;           // unpadded, one value per voxel
    std::vector<T> f;                // unpadded, K values per voxel: the encoded data term
    std::vector<T> w1, w1t;          // W1 packed for the dual (forward) and primal (adjoint) kernel
    std::vector<T> w2, w2t;          // W2 likewise (empty at the coarsest level)
    int64_t padded(int64_t z, int64_t y, int64_t x) const { return ((z + 1) * sy + y + 1) * sx + x + 1; }
    int64_t paddedVoxels() const { return (nz + 2) * sy * sx; }
    int64_t voxels() const { return nz * ny * nx; }
  };
  /// The iteration's variables of one level, as copied between iterations of the reverse pass.
  struct Variables {
    std::vector<T> u, u_bar, m, lambda;
  };
  using Snapshot = std::vector<Variables>;
  /// What the reverse pass needs of one iteration beyond its states before and after: per level,
  /// voxel and label the projection's factor 1/max(‖m + σ·(…)‖, 1) (< 1 where it was active).
  using Tape = std::vector<std::vector<T>>;

  /// Adjoints of one level's variables (same layouts; the padded ones keep a zero halo) and the
  /// gradient accumulators.
  struct Adjoint {
    std::vector<T> u, u_bar, m, lambda;
    std::vector<T> f;       // unpadded, K per voxel
    std::vector<T> w1, w2;  // [8][K][3K padded]: tap, input channel, output channel
  };

  void dualStep(int64_t l);
  void primalStep(int64_t l);
  /// coupling_dual_ ← W2_l ū_{l+1} on level l+1's grid (unpadded, dual-kernel width per voxel).
  void coarseDualCoupling(int64_t l);
  /// coupling_primal_ ← level l+1's grid: W2_lᵀ m_{l+1} (reference mode), or level l's grid:
  /// W2_{l−1}ᵀ Upᵀ m_{l−1} (exact adjoint) — see primalStep.
  void coarsePrimalCoupling(int64_t l);
  /// out (padded on `coarse`'s grid, zero halo) ← Upᵀ in: the sums of `fine`'s padded buffer
  /// `in` (C values per voxel) over 2×2×2 blocks.
  void blockSum(const Level& fine, const T* in, int64_t C, const Level& coarse, std::vector<T>& out) const;
  torch::Tensor toTensor(const Level& lv, const std::vector<T>& data, int64_t channels, bool padded) const;

  /// Copies the current variables into `s` (reusing its buffers).
  void snapshot(Snapshot& s) const;
  void reverseIterate(const Snapshot& before, const Snapshot& after, const Tape& tape);
  void reversePrimalStep(int64_t l, const Snapshot& after);
  void reverseDualStep(int64_t l, const Snapshot& before, const Snapshot& after, const Tape& tape);
  /// dst (padded, zero halo) += the 2×2×2 convolution of `in` (padded, cin values per voxel) with
  /// the packed kernel w (forward: K → 3K, adjoint: 3K → K) over `grid`'s interior.
  void convolveAdd(const Level& grid, const T* in, int64_t cin, const std::vector<T>& w, int64_t cout,
                   bool adjoint, T* dst) const;
  /// acc[d][i][o] += Σ_x a[x][o] · b[x + d][i] over `grid`'s interior voxels x (a: 3K, b: K values
  /// per voxel, padded): the weight gradient of a 2×2×2 kernel.
  void weightGradient(const Level& grid, const T* a, const T* b, std::vector<T>& acc) const;

  int64_t K_;
  bool exact_adjoint_;
  T sigma_, tau_;
  std::vector<Level> levels_;
  std::vector<T> coupling_dual_, coupling_primal_;  // scratch, see the coupling functions
  std::vector<T> block_sum_;                        // exact adjoint: Upᵀ m, padded
  int threads_;
  Tape* tape_ = nullptr;  // recorded by dualStep when set
  /// Records the next `n` iterations into `s` (reusing its buffers).
  void runSegment(int64_t n, Segment& s);
  /// A segment's buffers from the pool, returned to it when the last reference goes.
  static std::shared_ptr<Segment> pooledSegment();

  /// The reverse pass's buffers: its recomputed segment, adjoints and scratch.
  struct Workspace {
    std::unique_ptr<Segment> recomputed;
    std::vector<Adjoint> adjoint;
    std::vector<T> scratch_k, scratch_3k, coarse_k, coarse_3k;
  };
  Workspace ws_;
};

template <typename T>
struct BasicFusedPrimalDual<T>::Segment {
  std::vector<Snapshot> states;
  std::vector<Tape> tapes;
};

/// The float solver that reconstruct runs.
using FusedPrimalDual = BasicFusedPrimalDual<float>;

extern template class BasicFusedPrimalDual<float>;
extern template class BasicFusedPrimalDual<double>;

}  // namespace semfuse::nn::internal
