#pragma once
/// @file The register-blocked 2×2×2 convolution rows the fused primal-dual solver is built from
/// (its forward iteration and its reverse pass), for float and double. Internal (includes
/// LibTorch, for packing weights and the thread count).
///
/// A volume is stored channels-last with a one-voxel zero halo, so that every tap of a kernel
/// reads inside the buffer without bounds checks; kernels are packed so that one tap and input
/// channel is a contiguous row of output channels, padded to whole vector registers.

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::nn::internal::fused {

/// 32 bytes of T: one 256-bit register with AVX2 / AVX-512VL (8 floats or 4 doubles), and for
/// float a 128-bit half (4 floats). GCC's vector extension lowers them to whatever the target
/// has. Outputs are packed to multiples of 4 values: K = 12 labels and their 3K = 36 dual
/// components are then 1.5 and 4.5 registers of floats with no lane wasted (whole 256-bit
/// registers would waste 25 % and 10 %; 512-bit ones 25 % and 25 %, and AMD Zen 4 executes
/// 512-bit FMAs at half the rate of 256-bit ones anyway).
template <typename T>
struct Simd {
  typedef T vec __attribute__((vector_size(32)));
  typedef T half __attribute__((vector_size(16)));
  static constexpr int lanes = 32 / sizeof(T);
  static constexpr int granule = 4;  ///< values per voxel are packed to multiples of this
};

/// Output widths up to 96 values (3K ≤ 96: K ≤ 32); the projection works in groups of 8 labels.
constexpr int kMaxWidth = 96;
constexpr int kMaxLabels = 32;

/// n values per voxel packed for the kernels: rounded up to Simd<T>::granule.
template <typename T>
int64_t packedWidth(int64_t n) {
  constexpr int g = Simd<T>::granule;
  return (n + g - 1) / g * g;
}

/// W values as NV whole registers plus, if W is not a multiple of the lanes, one half register.
template <typename T, int W>
struct Split {
  static constexpr int lanes = Simd<T>::lanes;
  static constexpr int whole = W / lanes;
  static constexpr bool has_half = W % lanes != 0;
  static constexpr int registers = whole + (has_half ? 1 : 0);
  static_assert(W % Simd<T>::granule == 0 && (!has_half || W % lanes == lanes / 2), "unsupported width");
};

/// R consecutive voxels of a row of the 2×2×2 convolution: out[r][o] = Σ_d Σ_j w[d][j][o] ·
/// in[r·stride + off[d] + j] for W outputs o, with the accumulators in registers; then
/// epi(first + skip, out[skip], R − skip) for the voxels from `skip` on.
template <typename T, int W, int R, typename Epilogue>
inline void convGroup(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t first,
                      int skip, Epilogue& epi) {
  using vec = typename Simd<T>::vec;
  using half = typename Simd<T>::half;
  using S = Split<T, W>;
  constexpr int NV = S::whole, lanes = S::lanes;
  vec acc[R][NV > 0 ? NV : 1];
  half acc_h[R];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < NV; ++v) acc[r][v] = vec{};
    acc_h[r] = half{};
  }
  for (int d = 0; d < 8; ++d) {
    const T* p = in + off[d];
    const T* wd = w + int64_t(d) * cin * W;
    for (int j = 0; j < cin; ++j) {
      vec wv[NV > 0 ? NV : 1];
      half wh{};
      for (int v = 0; v < NV; ++v) {
        std::memcpy(&wv[v], wd + j * W + v * lanes, sizeof(vec));
        // Keep the weights in registers: otherwise GCC folds each use into a memory operand of
        // its FMA and the loop becomes bound by loads (R + R·NV per R·NV FMAs) instead of FMAs.
        __asm__("" : "+v"(wv[v]));
      }
      if constexpr (S::has_half) {
        std::memcpy(&wh, wd + j * W + NV * lanes, sizeof(half));
        __asm__("" : "+v"(wh));
      }
      for (int r = 0; r < R; ++r) {
        const T s = p[r * stride + j];
        for (int v = 0; v < NV; ++v) acc[r][v] += s * wv[v];
        if constexpr (S::has_half) acc_h[r] += s * wh;
      }
    }
  }
  alignas(32) T out[R][W];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < NV; ++v) std::memcpy(&out[r][v * lanes], &acc[r][v], sizeof(vec));
    if constexpr (S::has_half) std::memcpy(&out[r][NV * lanes], &acc_h[r], sizeof(half));
  }
  epi(first + skip, &out[skip][0], R - skip);
}

/// A whole row of `count` voxels; groups of R sized so that the accumulators and one weight row
/// fit the 32 vector registers of AVX-512VL (16 with AVX2 spill a little, still correct).
template <typename T, int W, typename Epilogue>
void convRow(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t count,
             Epilogue& epi) {
  constexpr int NR = Split<T, W>::registers;
  constexpr int R = NR <= 2 ? 8 : NR <= 3 ? 6 : NR <= 6 ? 4 : 2;
  if (count < R) {
    for (int64_t x = 0; x < count; ++x) convGroup<T, W, 1>(in + x * stride, off, stride, cin, w, x, 0, epi);
    return;
  }
  int64_t x = 0;
  for (; x + R <= count; x += R) convGroup<T, W, R>(in + x * stride, off, stride, cin, w, x, 0, epi);
  // The tail as one more full group ending at the row's end, of which only the voxels not done
  // yet are passed on: a group of one voxel runs ~R times slower per voxel (one FMA chain per
  // output vector), and the convolution's input is never written by the step, so recomputing
  // the overlap is exact.
  if (x < count) {
    const int64_t start = count - R;
    convGroup<T, W, R>(in + start * stride, off, stride, cin, w, start, static_cast<int>(x - start), epi);
  }
}

/// The widths the kernels are compiled for: packedWidth values up to kMaxWidth, of which float
/// uses half registers only where the width needs one.
#define SEMFUSE_FUSED_WIDTHS(X)                                                                     \
  X(4) X(8) X(12) X(16) X(20) X(24) X(28) X(32) X(36) X(40) X(44) X(48) X(52) X(56) X(60) X(64) \
  X(68) X(72) X(76) X(80) X(84) X(88) X(92) X(96)

/// convRow for an output of `width` values per voxel (a packedWidth, ≤ kMaxWidth).
template <typename T, typename Epilogue>
void convRowDispatch(int64_t width, const T* in, const int64_t* off, int64_t stride, int cin, const T* w,
                     int64_t count, Epilogue& epi) {
  switch (width) {
#define SEMFUSE_CASE(n) \
  case n:               \
    return convRow<T, n>(in, off, stride, cin, w, count, epi);
    SEMFUSE_FUSED_WIDTHS(SEMFUSE_CASE)
#undef SEMFUSE_CASE
    default:
      break;
  }
  throw std::invalid_argument("fused primal-dual: output width " + std::to_string(width) + " is not supported");
}

/// The weight gradient of a 2×2×2 kernel over one row of `count` voxels: acc[d][i][o] +=
/// Σ_x a[x][o] · b[x + shift_d][i] for the 8 taps d (a: W values read per voxel, `a_stride`
/// values apart; b: `cin` values per voxel; shift in values; acc: [8][cin][W]). For each tap and
/// block of IB input channels the IB × W accumulators stay in registers over the row: a matrix
/// product with a huge inner dimension and a tiny output, which BLAS handles badly (it repacks
/// the whole input for each tap).
template <typename T, int W>
void weightGradientRow(const T* a, int64_t a_stride, const T* b, int64_t cin, const int64_t* shift, int64_t count,
                       T* acc) {
  using vec = typename Simd<T>::vec;
  using half = typename Simd<T>::half;
  using S = Split<T, W>;
  constexpr int NV = S::whole, lanes = S::lanes, NR = S::registers;
  constexpr int IB = NR <= 2 ? 8 : NR <= 3 ? 6 : NR <= 5 ? 4 : NR <= 8 ? 2 : 1;
  for (int d = 0; d < 8; ++d) {
    const T* bd = b + shift[d];
    for (int64_t i0 = 0; i0 < cin; i0 += IB) {
      const int ib = static_cast<int>(std::min<int64_t>(IB, cin - i0));
      vec s[IB][NV > 0 ? NV : 1];
      half sh[IB];
      for (int ii = 0; ii < IB; ++ii) {
        T* row = acc + (d * cin + i0 + ii) * W;
        for (int v = 0; v < NV; ++v) s[ii][v] = vec{};
        sh[ii] = half{};
        if (ii >= ib) continue;
        for (int v = 0; v < NV; ++v) std::memcpy(&s[ii][v], row + v * lanes, sizeof(vec));
        if constexpr (S::has_half) std::memcpy(&sh[ii], row + NV * lanes, sizeof(half));
      }
      auto accumulate = [&](int n) {
        for (int64_t x = 0; x < count; ++x) {
          vec av[NV > 0 ? NV : 1];
          half ah{};
          for (int v = 0; v < NV; ++v) std::memcpy(&av[v], a + x * a_stride + v * lanes, sizeof(vec));
          if constexpr (S::has_half) std::memcpy(&ah, a + x * a_stride + NV * lanes, sizeof(half));
          const T* bx = bd + x * cin + i0;
          for (int ii = 0; ii < n; ++ii) {
            for (int v = 0; v < NV; ++v) s[ii][v] += bx[ii] * av[v];
            if constexpr (S::has_half) sh[ii] += bx[ii] * ah;
          }
        }
      };
      if (ib == IB) accumulate(IB);  // a constant trip count: the inner loops unroll
      else accumulate(ib);
      for (int ii = 0; ii < ib; ++ii) {
        T* row = acc + (d * cin + i0 + ii) * W;
        for (int v = 0; v < NV; ++v) std::memcpy(row + v * lanes, &s[ii][v], sizeof(vec));
        if constexpr (S::has_half) std::memcpy(row + NV * lanes, &sh[ii], sizeof(half));
      }
    }
  }
}

/// weightGradientRow for `width` values of a per voxel (a packedWidth, ≤ kMaxWidth).
template <typename T>
void weightGradientRowDispatch(int64_t width, const T* a, int64_t a_stride, const T* b, int64_t cin,
                               const int64_t* shift, int64_t count, T* acc) {
  switch (width) {
#define SEMFUSE_CASE(n) \
  case n:               \
    return weightGradientRow<T, n>(a, a_stride, b, cin, shift, count, acc);
    SEMFUSE_FUSED_WIDTHS(SEMFUSE_CASE)
#undef SEMFUSE_CASE
    default:
      break;
  }
  throw std::invalid_argument("fused primal-dual: gradient width " + std::to_string(width) + " is not supported");
}

/// Packs a [C_out, C_in, 2, 2, 2] cross-correlation kernel for convGroup. forward: out(x) = Σ_d
/// w[:, :, d] in(x + d), packed [d][C_in][C_out padded]. adjoint: out(x) = Σ_d w[:, :, d]ᵀ
/// in(x − d), packed [d][C_out][C_in padded].
template <typename T>
std::vector<T> packKernel(const torch::Tensor& weight, bool adjoint) {
  const torch::Tensor w = weight.detach().to(torch::kCPU, c10::CppTypeToScalarType<T>::value).contiguous();
  const int64_t co = w.size(0), ci = w.size(1);
  const int64_t in = adjoint ? co : ci, out = adjoint ? ci : co, width = packedWidth<T>(out);
  std::vector<T> packed(static_cast<size_t>(8 * in * width), T(0));
  const T* src = w.data_ptr<T>();
  for (int64_t o = 0; o < co; ++o)
    for (int64_t i = 0; i < ci; ++i)
      for (int64_t d = 0; d < 8; ++d) {
        const T value = src[(o * ci + i) * 8 + d];
        const int64_t j = adjoint ? o : i, k = adjoint ? i : o;
        packed[static_cast<size_t>((d * in + j) * width + k)] = value;
      }
  return packed;
}

/// Voxel offsets of the 8 kernel taps d = (dz, dy, dx) ∈ {0, 1}³ (in the order of the packed
/// kernel: dx fastest) in a padded grid, times the channels per voxel; negative for the adjoint.
inline void tapOffsets(int64_t sy, int64_t sx, int64_t channels, bool adjoint, int64_t* off) {
  for (int64_t d = 0; d < 8; ++d) {
    const int64_t dz = d >> 2, dy = (d >> 1) & 1, dx = d & 1;
    off[d] = ((dz * sy + dy) * sx + dx) * channels * (adjoint ? -1 : 1);
  }
}

inline int threads() { return std::max(1, torch::get_num_threads()); }

}  // namespace semfuse::nn::internal::fused
