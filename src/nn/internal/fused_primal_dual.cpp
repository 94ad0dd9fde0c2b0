#include "nn/internal/fused_primal_dual.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace semfuse::nn::internal {

#ifndef SEMFUSE_R2
#define SEMFUSE_R2 8
#endif
namespace {

// Eight floats: one 256-bit register with AVX2 / AVX-512VL. GCC's vector extension lowers it to
// whatever the target has. 256-bit rather than 512-bit because the output widths (3K = 36 and
// K = 12 for K = 12) waste less when padded to multiples of 8 (40 and 16) than of 16 (48 and
// 16), and AMD Zen 4 executes 512-bit FMAs at half the rate of 256-bit ones anyway.
using v8 = float __attribute__((vector_size(32)));
constexpr int kLanes = 8;
constexpr int kMaxVectors = 12;  // output width ≤ 96 floats: 3K ≤ 96, K ≤ 32
constexpr int kMaxLabels = 32;  // a multiple of 8 (the projection works in groups of 8)

int64_t roundUpToLanes(int64_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

/// R consecutive voxels of a row of the 2×2×2 convolution: out[r][o] = Σ_d Σ_j w[d][j][o] ·
/// in[r·stride + off[d] + j], with the R × NV accumulators in registers; then
/// epi(first + skip, out[skip], R − skip) for the voxels from `skip` on.
template <int NV, int R, typename Epilogue>
inline void convGroup(const float* in, const int64_t* off, int64_t stride, int cin, const float* w,
                      int64_t first, int skip, Epilogue& epi) {
  v8 acc[R][NV];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = v8{};
  for (int d = 0; d < 8; ++d) {
    const float* p = in + off[d];
    const float* wd = w + int64_t(d) * cin * NV * kLanes;
    for (int j = 0; j < cin; ++j) {
      v8 wv[NV];
      for (int v = 0; v < NV; ++v) {
        std::memcpy(&wv[v], wd + (j * NV + v) * kLanes, sizeof(v8));
        // Keep the weights in registers: otherwise GCC folds each use into a memory operand of
        // its FMA and the loop becomes bound by loads (R + R·NV per R·NV FMAs) instead of FMAs.
        __asm__("" : "+v"(wv[v]));
      }
      for (int r = 0; r < R; ++r) {
        const float s = p[r * stride + j];
        for (int v = 0; v < NV; ++v) acc[r][v] += s * wv[v];
      }
    }
  }
  alignas(32) float out[R][NV * kLanes];
  std::memcpy(out, acc, sizeof(out));
  epi(first + skip, &out[skip][0], R - skip);
}

/// A whole row of `count` voxels; groups of R sized so that the accumulators and one weight row
/// fit the 32 vector registers of AVX-512VL (16 with AVX2 spill a little, still correct).
template <int NV, typename Epilogue>
void convRow(const float* in, const int64_t* off, int64_t stride, int cin, const float* w,
             int64_t count, Epilogue& epi) {
  constexpr int R = NV <= 2 ? SEMFUSE_R2 : NV <= 3 ? 6 : NV <= 6 ? 4 : 2;
  if (count < R) {
    for (int64_t x = 0; x < count; ++x) convGroup<NV, 1>(in + x * stride, off, stride, cin, w, x, 0, epi);
    return;
  }
  int64_t x = 0;
  for (; x + R <= count; x += R) convGroup<NV, R>(in + x * stride, off, stride, cin, w, x, 0, epi);
  // The tail as one more full group ending at the row's end, of which only the voxels not done
  // yet are passed on: a group of one voxel runs ~R times slower per voxel (one FMA chain per
  // output vector), and the convolution's input is never written by the step, so recomputing
  // the overlap is exact.
  if (x < count) {
    const int64_t start = count - R;
    convGroup<NV, R>(in + start * stride, off, stride, cin, w, start, static_cast<int>(x - start), epi);
  }
}

template <typename Epilogue>
void convRowDispatch(int64_t width, const float* in, const int64_t* off, int64_t stride, int cin,
                     const float* w, int64_t count, Epilogue& epi) {
  switch (width / kLanes) {
#define SEMFUSE_CASE(n) \
  case n:               \
    return convRow<n>(in, off, stride, cin, w, count, epi);
    SEMFUSE_CASE(1) SEMFUSE_CASE(2) SEMFUSE_CASE(3) SEMFUSE_CASE(4) SEMFUSE_CASE(5) SEMFUSE_CASE(6)
    SEMFUSE_CASE(7) SEMFUSE_CASE(8) SEMFUSE_CASE(9) SEMFUSE_CASE(10) SEMFUSE_CASE(11) SEMFUSE_CASE(12)
#undef SEMFUSE_CASE
    default:
      throw std::invalid_argument("FusedPrimalDual: output width " + std::to_string(width) +
                                  " exceeds " + std::to_string(kMaxVectors * kLanes));
  }
}

/// Packs a [C_out, C_in, 2, 2, 2] cross-correlation kernel for convGroup. forward: out(x) = Σ_d
/// w[:, :, d] in(x + d), packed [d][C_in][C_out padded]. adjoint: out(x) = Σ_d w[:, :, d]ᵀ
/// in(x − d), packed [d][C_out][C_in padded].
std::vector<float> packKernel(const torch::Tensor& weight, bool adjoint) {
  const torch::Tensor w = weight.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t co = w.size(0), ci = w.size(1);
  const int64_t in = adjoint ? co : ci, out = adjoint ? ci : co, width = roundUpToLanes(out);
  std::vector<float> packed(static_cast<size_t>(8 * in * width), 0.f);
  const float* src = w.data_ptr<float>();
  for (int64_t o = 0; o < co; ++o)
    for (int64_t i = 0; i < ci; ++i)
      for (int64_t d = 0; d < 8; ++d) {
        const float value = src[(o * ci + i) * 8 + d];
        const int64_t j = adjoint ? o : i, k = adjoint ? i : o;
        packed[static_cast<size_t>((d * in + j) * width + k)] = value;
      }
  return packed;
}

/// Voxel offsets of the 8 kernel taps d = (dz, dy, dx) ∈ {0, 1}³ (in the order of the packed
/// kernel: dx fastest) in a padded grid, times the channels per voxel; negative for the adjoint.
void tapOffsets(int64_t sy, int64_t sx, int64_t channels, bool adjoint, int64_t* off) {
  for (int64_t d = 0; d < 8; ++d) {
    const int64_t dz = d >> 2, dy = (d >> 1) & 1, dx = d & 1;
    off[d] = ((dz * sy + dy) * sx + dx) * channels * (adjoint ? -1 : 1);
  }
}

int threads() { return std::max(1, torch::get_num_threads()); }

}  // namespace

FusedPrimalDual::FusedPrimalDual(const PrimalDualNetImpl& net,
                                 const std::vector<torch::Tensor>& f_tilde)
    : K_(net.options().num_labels()),
      exact_adjoint_(net.options().exact_adjoint()),
      sigma_(static_cast<float>(net.options().sigma())),
      tau_(static_cast<float>(net.options().tau())) {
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
    const size_t padded = static_cast<size_t>((lv.nz + 2) * lv.sy * lv.sx);
    lv.u.assign(padded * K_, 0.f);
#pragma omp parallel for schedule(static) num_threads(threads())
    for (int64_t z = 0; z < lv.nz; ++z)
      for (int64_t y = 0; y < lv.ny; ++y)
        std::fill_n(lv.u.begin() + lv.padded(z, y, 0) * K_, lv.nx * K_, 1.f / static_cast<float>(K_));
    lv.u_bar = lv.u;
    lv.m.assign(padded * 3 * K_, 0.f);
    lv.lambda.assign(static_cast<size_t>(lv.voxels()), 0.f);
    const torch::Tensor cl = t.detach().to(torch::kCPU, torch::kFloat32).permute({0, 2, 3, 4, 1}).contiguous();
    lv.f.assign(cl.data_ptr<float>(), cl.data_ptr<float>() + cl.numel());
    auto& level = mutable_net.level(l);
    lv.w1 = packKernel(level->w1, false);
    lv.w1t = packKernel(level->w1, true);
    if (level->w2.defined()) {
      lv.w2 = packKernel(level->w2, false);
      lv.w2t = packKernel(level->w2, true);
    }
  }
}

bool FusedPrimalDual::supports(int64_t num_labels) {
  return num_labels >= 1 && roundUpToLanes(3 * num_labels) <= kMaxVectors * kLanes;
}

void FusedPrimalDual::iterate() {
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

void FusedPrimalDual::coarseDualCoupling(int64_t l) {
  const Level& c = levels_[static_cast<size_t>(l + 1)];
  const int64_t K = K_, width = roundUpToLanes(3 * K);
  coupling_dual_.resize(static_cast<size_t>(c.voxels() * width));
  int64_t off[8];
  tapOffsets(c.sy, c.sx, K, false, off);
  const float* w = levels_[static_cast<size_t>(l)].w2.data();
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads())
  for (int64_t z = 0; z < c.nz; ++z)
    for (int64_t y = 0; y < c.ny; ++y) {
      float* dst = coupling_dual_.data() + (z * c.ny + y) * c.nx * width;
      auto store = [&](int64_t x0, const float* acc, int n) {
        std::memcpy(dst + x0 * width, acc, sizeof(float) * static_cast<size_t>(n * width));
      };
      convRowDispatch(width, c.u_bar.data() + c.padded(z, y, 0) * K, off, K, static_cast<int>(K), w, c.nx, store);
    }
}

void FusedPrimalDual::dualStep(int64_t l) {
  Level& lv = levels_[static_cast<size_t>(l)];
  const bool coupled = l + 1 < static_cast<int64_t>(levels_.size());
  if (coupled) coarseDualCoupling(l);
  const int64_t K = K_, width = roundUpToLanes(3 * K);
  const int64_t cny = lv.ny / 2, cnx = lv.nx / 2;
  const float sigma = sigma_;
  int64_t off[8];
  tapOffsets(lv.sy, lv.sx, K, false, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads())
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      const float* u_bar = lv.u_bar.data() + lv.padded(z, y, 0) * K;
      float* m = lv.m.data() + lv.padded(z, y, 0) * 3 * K;
      float* lambda = lv.lambda.data() + (z * lv.ny + y) * lv.nx;
      const float* cross = coupled ? coupling_dual_.data() + ((z / 2) * cny + y / 2) * cnx * width : nullptr;
      // docs/method.md §5 steps 1–2 for the voxels of this group (PrimalDualNetImpl::iterate).
      auto step = [&](int64_t x0, const float* acc, int n) {
        for (int r = 0; r < n; ++r) {
          const int64_t x = x0 + r;
          const float* g = acc + r * width;
          const float* c = cross ? cross + (x / 2) * width : nullptr;
          float* mx = m + x * 3 * K;
          // In groups of 8 labels with fixed trip counts, so that GCC vectorises the square
          // roots (-fno-math-errno, set for this file) and divisions; written per label they cost
          // as much as a third of the convolution.
          alignas(32) float v[3 * kMaxLabels];
          for (int64_t o = 0; o < 3 * K; ++o) v[o] = mx[o] + sigma * (c ? g[o] + c[o] : g[o]);
          std::fill(v + 3 * K, v + 3 * ((K + 7) / 8 * 8), 0.f);  // the last group's unused labels
          for (int64_t k0 = 0; k0 < K; k0 += 8) {
            float* p = v + 3 * k0;
            float scale[8];
            for (int i = 0; i < 8; ++i)
              scale[i] = 1.f / std::sqrt(std::max(p[3 * i] * p[3 * i] + p[3 * i + 1] * p[3 * i + 1] +
                                                      p[3 * i + 2] * p[3 * i + 2],
                                                  1.f));
            for (int i = 0; i < 8; ++i)
              for (int j = 0; j < 3; ++j) p[3 * i + j] *= scale[i];
          }
          std::copy_n(v, 3 * K, mx);
          float sum = 0.f;
          for (int64_t k = 0; k < K; ++k) sum += u_bar[x * K + k];
          lambda[x] += sigma * (sum - 1.f);
        }
      };
      convRowDispatch(width, u_bar, off, K, static_cast<int>(K), lv.w1.data(), lv.nx, step);
    }
}

void FusedPrimalDual::coarsePrimalCoupling(int64_t l) {
  const int64_t K = K_, width = roundUpToLanes(K);
  const Level* grid = nullptr;  // where the coupling is computed
  const float* input = nullptr;
  const float* w = nullptr;
  if (!exact_adjoint_) {
    // W2_lᵀ m_{l+1} on level l+1's grid, upsampled by primalStep.
    grid = &levels_[static_cast<size_t>(l + 1)];
    input = grid->m.data();
    w = levels_[static_cast<size_t>(l)].w2t.data();
  } else {
    // W2_{l−1}ᵀ Upᵀ m_{l−1} on level l's grid: first the sums of the finer dual over 2×2×2 blocks.
    grid = &levels_[static_cast<size_t>(l)];
    const Level& fine = levels_[static_cast<size_t>(l - 1)];
    const int64_t C = 3 * K;
    block_sum_.assign(static_cast<size_t>((grid->nz + 2) * grid->sy * grid->sx * C), 0.f);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads())
    for (int64_t z = 0; z < grid->nz; ++z)
      for (int64_t y = 0; y < grid->ny; ++y)
        for (int64_t x = 0; x < grid->nx; ++x) {
          float* dst = block_sum_.data() + grid->padded(z, y, x) * C;
          for (int64_t d = 0; d < 8; ++d) {
            const float* src = fine.m.data() + fine.padded(2 * z + (d >> 2), 2 * y + ((d >> 1) & 1), 2 * x + (d & 1)) * C;
            for (int64_t o = 0; o < C; ++o) dst[o] += src[o];
          }
        }
    input = block_sum_.data();
    w = levels_[static_cast<size_t>(l - 1)].w2t.data();
  }
  coupling_primal_.resize(static_cast<size_t>(grid->voxels() * width));
  int64_t off[8];
  tapOffsets(grid->sy, grid->sx, 3 * K, true, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads())
  for (int64_t z = 0; z < grid->nz; ++z)
    for (int64_t y = 0; y < grid->ny; ++y) {
      float* dst = coupling_primal_.data() + (z * grid->ny + y) * grid->nx * width;
      auto store = [&](int64_t x0, const float* acc, int n) {
        std::memcpy(dst + x0 * width, acc, sizeof(float) * static_cast<size_t>(n * width));
      };
      convRowDispatch(width, input + grid->padded(z, y, 0) * 3 * K, off, 3 * K, static_cast<int>(3 * K), w,
                      grid->nx, store);
    }
}

void FusedPrimalDual::primalStep(int64_t l) {
  Level& lv = levels_[static_cast<size_t>(l)];
  const int64_t L = static_cast<int64_t>(levels_.size());
  // Reference mode: + Up(W2_lᵀ m_{l+1}) except at the coarsest level; exact adjoint:
  // + W2_{l−1}ᵀ Upᵀ m_{l−1} except at the finest.
  const bool coupled = exact_adjoint_ ? l > 0 : l + 1 < L;
  if (coupled) coarsePrimalCoupling(l);
  const bool upsampled = coupled && !exact_adjoint_;
  const int64_t K = K_, width = roundUpToLanes(K);
  const int64_t cny = upsampled ? lv.ny / 2 : lv.ny, cnx = upsampled ? lv.nx / 2 : lv.nx;
  const float tau = tau_;
  int64_t off[8];
  tapOffsets(lv.sy, lv.sx, 3 * K, true, off);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads())
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      float* u = lv.u.data() + lv.padded(z, y, 0) * K;
      float* u_bar = lv.u_bar.data() + lv.padded(z, y, 0) * K;
      const float* f = lv.f.data() + (z * lv.ny + y) * lv.nx * K;
      const float* lambda = lv.lambda.data() + (z * lv.ny + y) * lv.nx;
      const int64_t cz = upsampled ? z / 2 : z, cy = upsampled ? y / 2 : y;
      const float* cross = coupled ? coupling_primal_.data() + (cz * cny + cy) * cnx * width : nullptr;
      // docs/method.md §5 steps 3–4 (PrimalDualNetImpl::iterate).
      auto step = [&](int64_t x0, const float* acc, int n) {
        for (int r = 0; r < n; ++r) {
          const int64_t x = x0 + r;
          const float* div = acc + r * width;
          const float* c = cross ? cross + (upsampled ? x / 2 : x) * width : nullptr;
          float* __restrict ux = u + x * K;
          float* __restrict ubx = u_bar + x * K;
          const float* fx = f + x * K;
          const float lx = lambda[x];
          // min/max rather than std::clamp: branch-free and vectorised over k.
          for (int64_t k = 0; k < K; ++k) {
            const float d = c ? div[k] + c[k] : div[k];
            const float previous = ux[k];
            const float next = std::min(std::max(previous - tau * ((fx[k] + lx) + d), 0.f), 1.f);
            ux[k] = next;
            ubx[k] = 2.f * next - previous;
          }
        }
      };
      convRowDispatch(width, lv.m.data() + lv.padded(z, y, 0) * 3 * K, off, 3 * K, static_cast<int>(3 * K),
                      lv.w1t.data(), lv.nx, step);
    }
}

torch::Tensor FusedPrimalDual::toTensor(const Level& lv, const std::vector<float>& data, int64_t channels,
                                        bool padded) const {
  torch::Tensor t = torch::empty({1, lv.nz, lv.ny, lv.nx, channels}, torch::kFloat32);
  float* dst = t.data_ptr<float>();
#pragma omp parallel for schedule(static) num_threads(threads())
  for (int64_t z = 0; z < lv.nz; ++z)
    for (int64_t y = 0; y < lv.ny; ++y) {
      const int64_t src = padded ? lv.padded(z, y, 0) : (z * lv.ny + y) * lv.nx;
      std::copy_n(data.begin() + src * channels, lv.nx * channels, dst + (z * lv.ny + y) * lv.nx * channels);
    }
  return t.permute({0, 4, 1, 2, 3}).contiguous();
}

torch::Tensor FusedPrimalDual::finestPrimal() const { return primal(0); }

torch::Tensor FusedPrimalDual::primal(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.u, K_, true);
}

torch::Tensor FusedPrimalDual::dual(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.m, 3 * K_, true);
}

torch::Tensor FusedPrimalDual::multiplier(int64_t level) const {
  const Level& lv = levels_.at(static_cast<size_t>(level));
  return toTensor(lv, lv.lambda, 1, false);
}

}  // namespace semfuse::nn::internal
