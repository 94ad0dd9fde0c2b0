// The reverse pass of the fused primal-dual iteration: the adjoint of each step of
// docs/method.md §5, in the reverse order of BasicFusedPrimalDual::iterate, on the same
// padded channels-last buffers and convolution rows as the forward iteration.
//
// Each variable is written at most once per iteration, so what a step read is either the
// iteration's state before (if its writer comes later) or after (if earlier): the reverse of
// one iteration needs those two states and, for the unit-ball projection, the factor
// 1/max(‖v‖, 1) the dual step recorded per label.
#include "nn/internal/fused_primal_dual.h"

#include "nn/internal/fused_kernels.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace semfuse::nn::internal {

using fused::convRowDispatch;
using fused::packedWidth;
using fused::tapOffsets;

namespace {

template <typename T>
torch::Tensor wrap(const T* data, std::vector<int64_t> sizes) {
  return torch::from_blob(const_cast<T*>(data), sizes, c10::CppTypeToScalarType<T>::value);
}

}  // namespace

template <typename T>
std::shared_ptr<typename BasicFusedPrimalDual<T>::Segment> BasicFusedPrimalDual<T>::pooledSegment() {
  // At most one segment per batch element is held between a training step's forward and
  // backward pass, so the pool stays as large as the largest batch.
  struct Pool {
    std::mutex mutex;
    std::vector<std::unique_ptr<Segment>> free;
  };
  static Pool pool;
  std::unique_ptr<Segment> s;
  {
    std::lock_guard<std::mutex> lock(pool.mutex);
    if (!pool.free.empty()) {
      s = std::move(pool.free.back());
      pool.free.pop_back();
    }
  }
  if (!s) s = std::make_unique<Segment>();
  return std::shared_ptr<Segment>(s.release(), [](Segment* back) {
    std::lock_guard<std::mutex> lock(pool.mutex);
    pool.free.emplace_back(back);
  });
}

template <typename T>
void BasicFusedPrimalDual<T>::runSegment(int64_t n, Segment& s) {
  s.states.resize(static_cast<size_t>(n + 1));
  // The buffers may come from a solver with another number of levels (the pool is shared).
  s.tapes.resize(static_cast<size_t>(n));
  for (Tape& tape : s.tapes) tape.resize(levels_.size());
  snapshot(s.states[0]);
  for (int64_t j = 0; j < n; ++j) {
    tape_ = &s.tapes[static_cast<size_t>(j)];
    iterate();
    snapshot(s.states[static_cast<size_t>(j + 1)]);
  }
  tape_ = nullptr;
}

template <typename T>
typename BasicFusedPrimalDual<T>::Record BasicFusedPrimalDual<T>::run(int64_t iterations, int64_t segment) {
  if (segment < 1) throw std::invalid_argument("FusedPrimalDual::run: the segment must be >= 1");
  Record record;
  if (iterations <= 0) return record;
  const int64_t last = (iterations - 1) / segment * segment;  // the first iteration of the last segment
  for (int64_t i = 0; i < last; ++i) {
    if (i % segment == 0) {
      std::vector<torch::Tensor> parts;
      for (const Level& lv : levels_)
        for (const std::vector<T>* v : {&lv.u, &lv.u_bar, &lv.m, &lv.lambda})
          parts.push_back(wrap(v->data(), {static_cast<int64_t>(v->size())}));
      record.checkpoints.push_back(torch::cat(parts));
    }
    iterate();
  }
  std::shared_ptr<Segment> kept = pooledSegment();
  runSegment(iterations - last, *kept);
  record.last = std::move(kept);
  return record;
}

template <typename T>
void BasicFusedPrimalDual<T>::snapshot(Snapshot& s) const {
  s.resize(levels_.size());
  for (size_t l = 0; l < levels_.size(); ++l) {
    const Level& lv = levels_[l];
    s[l].u.assign(lv.u.begin(), lv.u.end());
    s[l].u_bar.assign(lv.u_bar.begin(), lv.u_bar.end());
    s[l].m.assign(lv.m.begin(), lv.m.end());
    s[l].lambda.assign(lv.lambda.begin(), lv.lambda.end());
  }
}

template <typename T>
void BasicFusedPrimalDual<T>::convolveAdd(const Level& grid, const T* in, int64_t cin, const std::vector<T>& w,
                                          int64_t cout, bool adjoint, T* dst) const {
  const int64_t width = packedWidth<T>(cout);
  int64_t off[8];
  tapOffsets(grid.sy, grid.sx, cin, adjoint, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < grid.nz; ++z)
    for (int64_t y = 0; y < grid.ny; ++y) {
      T* row = dst + grid.padded(z, y, 0) * cout;
      auto add = [&](int64_t x0, const T* acc, int n) {
        for (int r = 0; r < n; ++r)
          for (int64_t o = 0; o < cout; ++o) row[(x0 + r) * cout + o] += acc[r * width + o];
      };
      convRowDispatch<T>(width, in + grid.padded(z, y, 0) * cin, off, cin, static_cast<int>(cin), w.data(), grid.nx,
                         add);
    }
}

template <typename T>
void BasicFusedPrimalDual<T>::weightGradient(const Level& grid, const T* a, const T* b, std::vector<T>& acc) const {
  const int64_t K = K_, width = packedWidth<T>(3 * K);
  int64_t shift[8];
  tapOffsets(grid.sy, grid.sx, K, false, shift);
#pragma omp parallel num_threads(threads_)
  {
    std::vector<T> mine(acc.size(), T(0));
#pragma omp for collapse(2) schedule(static)
    for (int64_t z = 0; z < grid.nz; ++z)
      for (int64_t y = 0; y < grid.ny; ++y)
        fused::weightGradientRowDispatch<T>(width, a + grid.padded(z, y, 0) * 3 * K, 3 * K,
                                            b + grid.padded(z, y, 0) * K, K, shift, grid.nx, mine.data());
#pragma omp critical
    for (size_t i = 0; i < acc.size(); ++i) acc[i] += mine[i];
  }
}

template <typename T>
void BasicFusedPrimalDual<T>::reversePrimalStep(int64_t l, const Snapshot& after) {
  // Forward: pre = u − τ(f̃ + λ + W1ᵀm + cross), u' = clip₀¹(pre), ū' = 2u' − u.
  const Level& lv = levels_[static_cast<size_t>(l)];
  Adjoint& a = ws_.adjoint[static_cast<size_t>(l)];
  const int64_t K = K_, L = static_cast<int64_t>(levels_.size());
  const T tau = tau_;
  const std::vector<T>& u_after = after[static_cast<size_t>(l)].u;
  std::vector<T>& g_div = ws_.scratch_k;  // adjoint of the divergence term W1ᵀm + cross, padded
  g_div.assign(static_cast<size_t>(lv.paddedVoxels() * K), T(0));
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y)
      for (int64_t x = 0; x < lv.nx; ++x) {
        const int64_t p = lv.padded(z, y, x) * K, v = (z * lv.ny + y) * lv.nx + x;
        T sum = 0;
        for (int64_t k = 0; k < K; ++k) {
          const T g = a.u[p + k] + T(2) * a.u_bar[p + k];
          // The clip passes the gradient where it did not act (0 < u' < 1).
          const T g_pre = u_after[p + k] > T(0) && u_after[p + k] < T(1) ? g : T(0);
          a.u[p + k] = g_pre - a.u_bar[p + k];
          a.u_bar[p + k] = 0;  // ū is overwritten, not read, by the primal step
          a.f[v * K + k] -= tau * g_pre;
          g_div[p + k] = -tau * g_pre;
          sum += g_pre;
        }
        a.lambda[v] -= tau * sum;
      }
  // W1ᵀ m: the adjoint of the adjoint convolution is the forward one.
  convolveAdd(lv, g_div.data(), K, lv.w1, 3 * K, false, a.m.data());
  weightGradient(lv, after[static_cast<size_t>(l)].m.data(), g_div.data(), a.w1);
  if (!exact_adjoint_ && l + 1 < L) {
    // cross = Up(W2_lᵀ m_{l+1}): on level l+1's grid with Upᵀ of the adjoint.
    const Level& c = levels_[static_cast<size_t>(l + 1)];
    blockSum(lv, g_div.data(), K, c, ws_.coarse_k);
    convolveAdd(c, ws_.coarse_k.data(), K, lv.w2, 3 * K, false, ws_.adjoint[static_cast<size_t>(l + 1)].m.data());
    weightGradient(c, after[static_cast<size_t>(l + 1)].m.data(), ws_.coarse_k.data(), a.w2);
  }
  if (exact_adjoint_ && l > 0) {
    // cross = W2_{l−1}ᵀ S, S = Upᵀ m_{l−1} on this level's grid; the adjoint of S goes back up
    // to each of its 2×2×2 finer voxels.
    const Level& fine = levels_[static_cast<size_t>(l - 1)];
    const Level& w_level = fine;
    blockSum(fine, after[static_cast<size_t>(l - 1)].m.data(), 3 * K, lv, ws_.coarse_3k);
    weightGradient(lv, ws_.coarse_3k.data(), g_div.data(), ws_.adjoint[static_cast<size_t>(l - 1)].w2);
    const int64_t width = packedWidth<T>(3 * K);
    T* g_m_fine = ws_.adjoint[static_cast<size_t>(l - 1)].m.data();
    int64_t off[8];
    tapOffsets(lv.sy, lv.sx, K, false, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
    for (int64_t z = 0; z < lv.nz; ++z)
      for (int64_t y = 0; y < lv.ny; ++y) {
        auto spread = [&](int64_t x0, const T* acc, int n) {
          for (int r = 0; r < n; ++r) {
            const int64_t x = x0 + r;
            for (int64_t d = 0; d < 8; ++d) {
              T* dst = g_m_fine + fine.padded(2 * z + (d >> 2), 2 * y + ((d >> 1) & 1), 2 * x + (d & 1)) * 3 * K;
              for (int64_t o = 0; o < 3 * K; ++o) dst[o] += acc[r * width + o];
            }
          }
        };
        convRowDispatch<T>(width, g_div.data() + lv.padded(z, y, 0) * K, off, K, static_cast<int>(K),
                           w_level.w2.data(), lv.nx, spread);
      }
  }
}

template <typename T>
void BasicFusedPrimalDual<T>::reverseDualStep(int64_t l, const Snapshot& before, const Snapshot& after,
                                              const Tape& tape) {
  // Forward: v = m + σ(W1 ū + Up(W2 ū_{l+1})), m' = Π(v) = v·s, s = 1/max(‖v‖, 1) per label;
  // λ' = λ + σ(Σ_k ū_k − 1).
  const Level& lv = levels_[static_cast<size_t>(l)];
  Adjoint& a = ws_.adjoint[static_cast<size_t>(l)];
  const int64_t K = K_, L = static_cast<int64_t>(levels_.size());
  const T sigma = sigma_;
  const std::vector<T>& m_after = after[static_cast<size_t>(l)].m;
  const std::vector<T>& factor = tape[static_cast<size_t>(l)];
  std::vector<T>& g_v = ws_.scratch_3k;  // σ × the adjoint of v, padded
  g_v.assign(static_cast<size_t>(lv.paddedVoxels() * 3 * K), T(0));
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y)
      for (int64_t x = 0; x < lv.nx; ++x) {
        const int64_t p = lv.padded(z, y, x), v = (z * lv.ny + y) * lv.nx + x;
        const T g_lambda = a.lambda[v];
        for (int64_t k = 0; k < K; ++k) {
          T* g = a.m.data() + p * 3 * K + 3 * k;
          const T s = factor[v * K + k];
          if (s < T(1)) {
            // Where the projection acted, m' = v/‖v‖: its Jacobian (I − m'm'ᵀ)/‖v‖.
            const T* n = m_after.data() + p * 3 * K + 3 * k;
            const T dot = n[0] * g[0] + n[1] * g[1] + n[2] * g[2];
            for (int c = 0; c < 3; ++c) g[c] = s * (g[c] - n[c] * dot);
          }
          for (int c = 0; c < 3; ++c) g_v[p * 3 * K + 3 * k + c] = sigma * g[c];
          a.u_bar[p * K + k] += sigma * g_lambda;
        }
      }
  // W1 ū: the adjoint convolution into ū's adjoint, and the kernel's gradient.
  convolveAdd(lv, g_v.data(), 3 * K, lv.w1t, K, true, a.u_bar.data());
  weightGradient(lv, g_v.data(), before[static_cast<size_t>(l)].u_bar.data(), a.w1);
  if (l + 1 < L) {
    // Up(W2_l ū_{l+1}): the reference sweep read ū_{l+1} after this iteration's coarser primal
    // step, the exact adjoint mode before it.
    const Level& c = levels_[static_cast<size_t>(l + 1)];
    const Snapshot& read = exact_adjoint_ ? before : after;
    blockSum(lv, g_v.data(), 3 * K, c, ws_.coarse_3k);
    convolveAdd(c, ws_.coarse_3k.data(), 3 * K, lv.w2t, K, true, ws_.adjoint[static_cast<size_t>(l + 1)].u_bar.data());
    weightGradient(c, ws_.coarse_3k.data(), read[static_cast<size_t>(l + 1)].u_bar.data(), a.w2);
  }
}

template <typename T>
void BasicFusedPrimalDual<T>::reverseIterate(const Snapshot& before, const Snapshot& after, const Tape& tape) {
  const int64_t L = static_cast<int64_t>(levels_.size());
  if (!exact_adjoint_) {
    // Forward order D_{L−1}, P_{L−1}, …, D_0, P_0.
    for (int64_t l = 0; l < L; ++l) {
      reversePrimalStep(l, after);
      reverseDualStep(l, before, after, tape);
    }
    return;
  }
  // Forward order D_{L−1} … D_0, then P_{L−1} … P_0.
  for (int64_t l = 0; l < L; ++l) reversePrimalStep(l, after);
  for (int64_t l = 0; l < L; ++l) reverseDualStep(l, before, after, tape);
}

template <typename T>
typename BasicFusedPrimalDual<T>::Gradients BasicFusedPrimalDual<T>::backward(const Record& record, int64_t iterations,
                                                                             int64_t segment,
                                                                             const torch::Tensor& grad_u0) {
  const int64_t K = K_, L = static_cast<int64_t>(levels_.size());
  if (segment < 1) throw std::invalid_argument("FusedPrimalDual::backward: the segment must be >= 1");
  const int64_t segments = iterations > 0 ? (iterations + segment - 1) / segment : 0;
  const bool matches = segments == 0 ? record.checkpoints.empty() && !record.last
                                     : static_cast<int64_t>(record.checkpoints.size()) == segments - 1 && record.last &&
                                           static_cast<int64_t>(record.last->tapes.size()) ==
                                               iterations - (segments - 1) * segment;
  if (!matches)
    throw std::invalid_argument("FusedPrimalDual::backward: the record is not one of " + std::to_string(iterations) +
                                " iterations in segments of " + std::to_string(segment));
  const Level& finest = levels_[0];
  if (grad_u0.dim() != 5 || grad_u0.size(0) != 1 || grad_u0.size(1) != K || grad_u0.size(2) != finest.nz ||
      grad_u0.size(3) != finest.ny || grad_u0.size(4) != finest.nx)
    throw std::invalid_argument("FusedPrimalDual::backward: the gradient must match u0's shape");
  const auto dtype = c10::CppTypeToScalarType<T>::value;
  // The buffers (~50 MB for a 24³ training crop) persist per thread from one solver to the
  // next: fresh ones would be page-faulted in again on every training step.
  static thread_local Workspace cache;
  std::swap(ws_, cache);
  struct Return {
    Workspace& a;
    Workspace& b;
    ~Return() { std::swap(a, b); }
  } give_back{ws_, cache};
  if (!ws_.recomputed) ws_.recomputed = std::make_unique<Segment>();
  ws_.adjoint.resize(static_cast<size_t>(L));
  for (int64_t l = 0; l < L; ++l) {
    const Level& lv = levels_[static_cast<size_t>(l)];
    Adjoint& a = ws_.adjoint[static_cast<size_t>(l)];
    const size_t padded = static_cast<size_t>(lv.paddedVoxels());
    a.u.assign(padded * K, T(0));
    a.u_bar.assign(padded * K, T(0));
    a.m.assign(padded * 3 * K, T(0));
    a.lambda.assign(static_cast<size_t>(lv.voxels()), T(0));
    a.f.assign(static_cast<size_t>(lv.voxels() * K), T(0));
    const size_t kernel = static_cast<size_t>(8 * K * packedWidth<T>(3 * K));
    a.w1.assign(kernel, T(0));
    if (!lv.w2.empty()) a.w2.assign(kernel, T(0));
  }
  {
    const torch::Tensor g = grad_u0.detach().to(torch::kCPU, dtype).permute({0, 2, 3, 4, 1}).contiguous();
    const T* src = g.data_ptr<T>();
    for (int64_t z = 0; z < finest.nz; ++z)
      for (int64_t y = 0; y < finest.ny; ++y)
        std::copy_n(src + (z * finest.ny + y) * finest.nx * K, finest.nx * K,
                    ws_.adjoint[0].u.begin() + finest.padded(z, y, 0) * K);
  }

  for (int64_t s = segments - 1; s >= 0; --s) {
    const Segment* seg = record.last.get();
    if (s < segments - 1) {
      // Restore the checkpoint, then recompute the segment keeping every state and tape
      // (into buffers reused from segment to segment and step to step).
      const torch::Tensor flat = record.checkpoints[static_cast<size_t>(s)].contiguous();
      const T* src = flat.data_ptr<T>();
      for (Level& lv : levels_)
        for (std::vector<T>* v : {&lv.u, &lv.u_bar, &lv.m, &lv.lambda}) {
          std::copy_n(src, v->size(), v->begin());
          src += v->size();
        }
      runSegment(segment, *ws_.recomputed);
      seg = ws_.recomputed.get();
    }
    for (int64_t j = static_cast<int64_t>(seg->tapes.size()) - 1; j >= 0; --j)
      reverseIterate(seg->states[static_cast<size_t>(j)], seg->states[static_cast<size_t>(j + 1)],
                     seg->tapes[static_cast<size_t>(j)]);
  }

  Gradients out;
  for (int64_t l = 0; l < L; ++l) {
    const Level& lv = levels_[static_cast<size_t>(l)];
    const Adjoint& a = ws_.adjoint[static_cast<size_t>(l)];
    out.f_tilde.push_back(wrap(a.f.data(), {1, lv.nz, lv.ny, lv.nx, K}).permute({0, 4, 1, 2, 3}).contiguous());
    // [8][K][3K padded] → [3K, K, 2, 2, 2] (tap d = (dz, dy, dx), dx fastest, as the kernel's last dims).
    auto kernel = [&](const std::vector<T>& g) {
      return wrap(g.data(), {8, K, packedWidth<T>(3 * K)})
          .slice(2, 0, 3 * K)
          .permute({2, 1, 0})
          .reshape({3 * K, K, 2, 2, 2})
          .contiguous();
    };
    out.w1.push_back(kernel(a.w1));
    out.w2.push_back(a.w2.empty() ? torch::Tensor() : kernel(a.w2));
  }
  return out;
}

// Every member defined here (the header declares the class's explicit instantiations extern).
#define SEMFUSE_INSTANTIATE(T)                                                                           \
  template std::shared_ptr<BasicFusedPrimalDual<T>::Segment> BasicFusedPrimalDual<T>::pooledSegment();  \
  template void BasicFusedPrimalDual<T>::runSegment(int64_t, Segment&);                                 \
  template BasicFusedPrimalDual<T>::Record BasicFusedPrimalDual<T>::run(int64_t, int64_t);              \
  template void BasicFusedPrimalDual<T>::snapshot(Snapshot&) const;                                     \
  template void BasicFusedPrimalDual<T>::convolveAdd(const Level&, const T*, int64_t, const std::vector<T>&, \
                                                     int64_t, bool, T*) const;                           \
  template void BasicFusedPrimalDual<T>::weightGradient(const Level&, const T*, const T*, std::vector<T>&) const; \
  template void BasicFusedPrimalDual<T>::reversePrimalStep(int64_t, const Snapshot&);                   \
  template void BasicFusedPrimalDual<T>::reverseDualStep(int64_t, const Snapshot&, const Snapshot&, const Tape&); \
  template void BasicFusedPrimalDual<T>::reverseIterate(const Snapshot&, const Snapshot&, const Tape&);  \
  template BasicFusedPrimalDual<T>::Gradients BasicFusedPrimalDual<T>::backward(const Record&, int64_t, int64_t, \
                                                                              const torch::Tensor&);
SEMFUSE_INSTANTIATE(float)
SEMFUSE_INSTANTIATE(double)
#undef SEMFUSE_INSTANTIATE

}  // namespace semfuse::nn::internal
