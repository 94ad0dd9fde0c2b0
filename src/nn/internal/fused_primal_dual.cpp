#include "nn/internal/fused_primal_dual.h"

#include "nn/internal/fused_kernels.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace semfuse::nn::internal {

using fused::convRowDispatch;
using fused::kMaxLabels;
using fused::packKernel;
using fused::packedWidth;
using fused::tapOffsets;

template <typename T>
BasicFusedPrimalDual<T>::BasicFusedPrimalDual(const PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde)
    : K_(net.options().num_labels()),
      exact_adjoint_(net.options().exact_adjoint()),
      sigma_(static_cast<T>(net.options().sigma())),
      tau_(static_cast<T>(net.options().tau())),
      threads_(fused::threads()) {
  const int64_t L = net.options().levels();
  if (static_cast<int64_t>(f_tilde.size()) != L)
    throw std::invalid_argument("FusedPrimalDual: expected " + std::to_string(L) + " encoded levels");
  if (!supports(K_))
    throw std::invalid_argument("FusedPrimalDual: at most 32 labels are supported, got " + std::to_string(K_));
  auto& mutable_net = const_cast<PrimalDualNetImpl&>(net);  // level() has no const overload
  levels_.resize(static_cast<size_t>(L));
  for (int64_t l = 0; l < L; ++l) {
    const torch::Tensor& t = f_tilde[static_cast<size_t>(l)];
    if (t.dim() != 5 || t.size(0) != 1 || t.size(1) != K_)
      throw std::invalid_argument("FusedPrimalDual: level " + std::to_string(l) +
                                  " must be a [1, K, D, H, W] tensor");
    Level& lv = levels_[static_cast<size_t>(l)];
    lv.nz = t.size(2), lv.ny = t.size(3), lv.nx = t.size(4);
    if (l > 0) {
      const Level& fine = levels_[static_cast<size_t>(l - 1)];
      if (fine.nz != 2 * lv.nz || fine.ny != 2 * lv.ny || fine.nx != 2 * lv.nx)
        throw std::invalid_argument("FusedPrimalDual: level sizes must halve");
    }
    lv.sy = lv.ny + 2, lv.sx = lv.nx + 2;
    const size_t padded = static_cast<size_t>(lv.paddedVoxels());
    lv.u.assign(padded * K_, T(0));
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (int64_t z = 0; z < lv.nz; ++z)
      for (int64_t y = 0; y < lv.ny; ++y)
        std::fill_n(lv.u.begin() + lv.padded(z, y, 0) * K_, lv.nx * K_, T(1) / static_cast<T>(K_));
    lv.u_bar = lv.u;
    lv.m.assign(padded * 3 * K_, T(0));
    lv.lambda.assign(static_cast<size_t>(lv.voxels()), T(0));
    const torch::Tensor cl = t.detach()
                                 .to(torch::kCPU, c10::CppTypeToScalarType<T>::value)
                                 .permute({0, 2, 3, 4, 1})
                                 .contiguous();
    lv.f.assign(cl.data_ptr<T>(), cl.data_ptr<T>() + cl.numel());
    auto& level = mutable_net.level(l);
    lv.w1 = packKernel<T>(level->w1, false);
    lv.w1t = packKernel<T>(level->w1, true);
    if (level->w2.defined()) {
      lv.w2 = packKernel<T>(level->w2, false);
      lv.w2t = packKernel<T>(level->w2, true);
    }
  }
}

template <typename T>
bool BasicFusedPrimalDual<T>::supports(int64_t num_labels) {
  return num_labels >= 1 && num_labels <= kMaxLabels;
}

template <typename T>
void BasicFusedPrimalDual<T>::iterate() {
  const int64_t L = static_cast<int64_t>(levels_.size());
  if (!exact_adjoint_) {
    // The reference's coarse-to-fine sweep (see PrimalDualNetImpl::iterate).
    for (int64_t l = L - 1; l >= 0; --l) {
      dualStep(l);
      primalStep(l);
    }
    return;
  }
  for (int64_t l = L - 1; l >= 0; --l) dualStep(l);
  for (int64_t l = L - 1; l >= 0; --l) primalStep(l);
}

template <typename T>
void BasicFusedPrimalDual<T>::coarseDualCoupling(int64_t l) {
  const Level& c = levels_[static_cast<size_t>(l + 1)];
  const int64_t K = K_, width = packedWidth<T>(3 * K);
  coupling_dual_.resize(static_cast<size_t>(c.voxels() * width));
  int64_t off[8];
  tapOffsets(c.sy, c.sx, K, false, off);
  const T* w = levels_[static_cast<size_t>(l)].w2.data();
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < c.nz; ++z)
    for (int64_t y = 0; y < c.ny; ++y) {
      T* dst = coupling_dual_.data() + (z * c.ny + y) * c.nx * width;
      auto store = [&](int64_t x0, const T* acc, int n) {
        std::memcpy(dst + x0 * width, acc, sizeof(T) * static_cast<size_t>(n * width));
      };
      convRowDispatch<T>(width, c.u_bar.data() + c.padded(z, y, 0) * K, off, K, static_cast<int>(K), w, c.nx, store);
    }
}

template <typename T>
void BasicFusedPrimalDual<T>::dualStep(int64_t l) {
  Level& lv = levels_[static_cast<size_t>(l)];
  const bool coupled = l + 1 < static_cast<int64_t>(levels_.size());
  if (coupled) coarseDualCoupling(l);
  const int64_t K = K_, width = packedWidth<T>(3 * K);
  const int64_t cny = lv.ny / 2, cnx = lv.nx / 2;
  const T sigma = sigma_;
  T* recorded = nullptr;  // the projection factors, for the reverse pass
  if (tape_) {
    (*tape_)[static_cast<size_t>(l)].resize(static_cast<size_t>(lv.voxels() * K));
    recorded = (*tape_)[static_cast<size_t>(l)].data();
  }
  int64_t off[8];
  tapOffsets(lv.sy, lv.sx, K, false, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      const T* u_bar = lv.u_bar.data() + lv.padded(z, y, 0) * K;
      T* m = lv.m.data() + lv.padded(z, y, 0) * 3 * K;
      T* lambda = lv.lambda.data() + (z * lv.ny + y) * lv.nx;
      T* factors = recorded ? recorded + (z * lv.ny + y) * lv.nx * K : nullptr;
      const T* cross = coupled ? coupling_dual_.data() + ((z / 2) * cny + y / 2) * cnx * width : nullptr;
      // docs/method.md §5 steps 1–2 for the voxels of this group (PrimalDualNetImpl::iterate).
      auto step = [&](int64_t x0, const T* acc, int n) {
        for (int r = 0; r < n; ++r) {
          const int64_t x = x0 + r;
          const T* g = acc + r * width;
          const T* c = cross ? cross + (x / 2) * width : nullptr;
          T* mx = m + x * 3 * K;
          // In groups of 8 labels with fixed trip counts, so that GCC vectorises the square
          // roots (-fno-math-errno, set for this file) and divisions; written per label they cost
          // as much as a third of the convolution.
          alignas(32) T v[3 * kMaxLabels];
          alignas(32) T scale[kMaxLabels];
          for (int64_t o = 0; o < 3 * K; ++o) v[o] = mx[o] + sigma * (c ? g[o] + c[o] : g[o]);
          std::fill(v + 3 * K, v + 3 * ((K + 7) / 8 * 8), T(0));  // the last group's unused labels
          for (int64_t k0 = 0; k0 < K; k0 += 8) {
            T* p = v + 3 * k0;
            T* s = scale + k0;
            for (int i = 0; i < 8; ++i)
              s[i] = T(1) / std::sqrt(std::max(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] +
                                                   p[3 * i + 2] * p[3 * i + 2],
                                               T(1)));
            for (int i = 0; i < 8; ++i)
              for (int j = 0; j < 3; ++j) p[3 * i + j] *= s[i];
          }
          std::copy_n(v, 3 * K, mx);
          if (factors) std::copy_n(scale, K, factors + x * K);
          T sum = 0;
          for (int64_t k = 0; k < K; ++k) sum += u_bar[x * K + k];
          lambda[x] += sigma * (sum - T(1));
        }
      };
      convRowDispatch<T>(width, u_bar, off, K, static_cast<int>(K), lv.w1.data(), lv.nx, step);
    }
}

template <typename T>
void BasicFusedPrimalDual<T>::blockSum(const Level& fine, const T* in, int64_t C, const Level& coarse,
                                       std::vector<T>& out) const {
  out.assign(static_cast<size_t>(coarse.paddedVoxels() * C), T(0));
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < coarse.nz; ++z)
    for (int64_t y = 0; y < coarse.ny; ++y)
      for (int64_t x = 0; x < coarse.nx; ++x) {
        T* dst = out.data() + coarse.padded(z, y, x) * C;
        for (int64_t d = 0; d < 8; ++d) {
          const T* src = in + fine.padded(2 * z + (d >> 2), 2 * y + ((d >> 1) & 1), 2 * x + (d & 1)) * C;
          for (int64_t o = 0; o < C; ++o) dst[o] += src[o];
        }
      }
}

template <typename T>
void BasicFusedPrimalDual<T>::coarsePrimalCoupling(int64_t l) {
  const int64_t K = K_, width = packedWidth<T>(K);
  const Level* grid = nullptr;  // where the coupling is computed
  const T* input = nullptr;
  const T* w = nullptr;
  if (!exact_adjoint_) {
    // W2_lᵀ m_{l+1} on level l+1's grid, upsampled by primalStep.
    grid = &levels_[static_cast<size_t>(l + 1)];
    input = grid->m.data();
    w = levels_[static_cast<size_t>(l)].w2t.data();
  } else {
    // W2_{l−1}ᵀ Upᵀ m_{l−1} on level l's grid: first the sums of the finer dual over 2×2×2 blocks.
    grid = &levels_[static_cast<size_t>(l)];
    const Level& fine = levels_[static_cast<size_t>(l - 1)];
    blockSum(fine, fine.m.data(), 3 * K, *grid, block_sum_);
    input = block_sum_.data();
    w = levels_[static_cast<size_t>(l - 1)].w2t.data();
  }
  coupling_primal_.resize(static_cast<size_t>(grid->voxels() * width));
  int64_t off[8];
  tapOffsets(grid->sy, grid->sx, 3 * K, true, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < grid->nz; ++z)
    for (int64_t y = 0; y < grid->ny; ++y) {
      T* dst = coupling_primal_.data() + (z * grid->ny + y) * grid->nx * width;
      auto store = [&](int64_t x0, const T* acc, int n) {
        std::memcpy(dst + x0 * width, acc, sizeof(T) * static_cast<size_t>(n * width));
      };
      convRowDispatch<T>(width, input + grid->padded(z, y, 0) * 3 * K, off, 3 * K, static_cast<int>(3 * K), w,
                         grid->nx, store);
    }
}

template <typename T>
void BasicFusedPrimalDual<T>::primalStep(int64_t l) {
  Level& lv = levels_[static_cast<size_t>(l)];
  const int64_t L = static_cast<int64_t>(levels_.size());
  // Reference mode: + Up(W2_lᵀ m_{l+1}) except at the coarsest level; exact adjoint:
  // + W2_{l−1}ᵀ Upᵀ m_{l−1} except at the finest.
  const bool coupled = exact_adjoint_ ? l > 0 : l + 1 < L;
  if (coupled) coarsePrimalCoupling(l);
  const bool upsampled = coupled && !exact_adjoint_;
  const int64_t K = K_, width = packedWidth<T>(K);
  const int64_t cny = upsampled ? lv.ny / 2 : lv.ny, cnx = upsampled ? lv.nx / 2 : lv.nx;
  const T tau = tau_;
  int64_t off[8];
  tapOffsets(lv.sy, lv.sx, 3 * K, true, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      T* u = lv.u.data() + lv.padded(z, y, 0) * K;
      T* u_bar = lv.u_bar.data() + lv.padded(z, y, 0) * K;
      const T* f = lv.f.data() + (z * lv.ny + y) * lv.nx * K;
      const T* lambda = lv.lambda.data() + (z * lv.ny + y) * lv.nx;
      const int64_t cz = upsampled ? z / 2 : z, cy = upsampled ? y / 2 : y;
      const T* cross = coupled ? coupling_primal_.data() + (cz * cny + cy) * cnx * width : nullptr;
      // docs/method.md §5 steps 3–4 (PrimalDualNetImpl::iterate).
      auto step = [&](int64_t x0, const T* acc, int n) {
        for (int r = 0; r < n; ++r) {
          const int64_t x = x0 + r;
          const T* div = acc + r * width;
          const T* c = cross ? cross + (upsampled ? x / 2 : x) * width : nullptr;
          T* __restrict ux = u + x * K;
          T* __restrict ubx = u_bar + x * K;
          const T* fx = f + x * K;
          const T lx = lambda[x];
          // min/max rather than std::clamp: branch-free and vectorised over k.
          for (int64_t k = 0; k < K; ++k) {
            const T d = c ? div[k] + c[k] : div[k];
            const T previous = ux[k];
            const T next = std::min(std::max(previous - tau * ((fx[k] + lx) + d), T(0)), T(1));
            ux[k] = next;
            ubx[k] = T(2) * next - previous;
          }
        }
      };
      convRowDispatch<T>(width, lv.m.data() + lv.padded(z, y, 0) * 3 * K, off, 3 * K, static_cast<int>(3 * K),
                         lv.w1t.data(), lv.nx, step);
    }
}

template <typename T>
torch::Tensor BasicFusedPrimalDual<T>::toTensor(const Level& lv, const std::vector<T>& data, int64_t channels,
                                                bool padded) const {
  torch::Tensor t = torch::empty({1, lv.nz, lv.ny, lv.nx, channels}, c10::CppTypeToScalarType<T>::value);
  T* dst = t.data_ptr<T>();
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      const int64_t src = padded ? lv.padded(z, y, 0) : (z * lv.ny + y) * lv.nx;
      std::copy_n(data.begin() + src * channels, lv.nx * channels, dst + (z * lv.ny + y) * lv.nx * channels);
    }
  return t.permute({0, 4, 1, 2, 3}).contiguous();
}

template <typename T>
torch::Tensor BasicFusedPrimalDual<T>::finestPrimal() const {
  return primal(0);
}

template <typename T>
torch::Tensor BasicFusedPrimalDual<T>::primal(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.u, K_, true);
}

template <typename T>
torch::Tensor BasicFusedPrimalDual<T>::dual(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.m, 3 * K_, true);
}

template <typename T>
torch::Tensor BasicFusedPrimalDual<T>::multiplier(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.lambda, 1, false);
}

template class BasicFusedPrimalDual<float>;
template class BasicFusedPrimalDual<double>;

}  // namespace semfuse::nn::internal
