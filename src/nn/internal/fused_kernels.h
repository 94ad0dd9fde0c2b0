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

/// 32 bytes of T: one 256-bit register with AVX2 / AVX-512VL (8 floats or 4 doubles). GCC's
/// vector extension lowers it to whatever the target has. 256-bit rather than 512-bit because
/// the output widths (3K = 36 and K = 12 for K = 12) waste less when padded to multiples of 8
/// (40 and 16) than of 16 (48 and 16), and AMD Zen 4 executes 512-bit FMAs at half the rate of
/// 256-bit ones anyway.
template <typename T>
struct Simd {
  typedef T vec __attribute__((vector_size(32)));
  static constexpr int lanes = 32 / sizeof(T);
};

/// Output widths up to 96 values (3K ≤ 96: K ≤ 32); the projection works in groups of 8 labels.
constexpr int kMaxWidth = 96;
constexpr int kMaxLabels = 32;

template <typename T>
int64_t roundUpToLanes(int64_t n) {
  constexpr int lanes = Simd<T>::lanes;
  return (n + lanes - 1) / lanes * lanes;
}

/// R consecutive voxels of a row of the 2×2×2 convolution: out[r][o] = Σ_d Σ_j w[d][j][o] ·
/// in[r·stride + off[d] + j], with the R × NV accumulators in registers; then
/// epi(first + skip, out[skip], R − skip) for the voxels from `skip` on.
template <typename T, int NV, int R, typename Epilogue>
inline void convGroup(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t first,
                      int skip, Epilogue& epi) {
  using vec = typename Simd<T>::vec;
  constexpr int lanes = Simd<T>::lanes;
  vec acc[R][NV];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = vec{};
  for (int d = 0; d < 8; ++d) {
    const T* p = in + off[d];
    const T* wd = w + int64_t(d) * cin * NV * lanes;
    for (int j = 0; j < cin; ++j) {
      vec wv[NV];
      for (int v = 0; v < NV; ++v) {
        std::memcpy(&wv[v], wd + (j * NV + v) * lanes, sizeof(vec));
        // Keep the weights in registers: otherwise GCC folds each use into a memory operand of
        // its FMA and the loop becomes bound by loads (R + R·NV per R·NV FMAs) instead of FMAs.
        __asm__("" : "+v"(wv[v]));
      }
      for (int r = 0; r < R; ++r) {
        const T s = p[r * stride + j];
        for (int v = 0; v < NV; ++v) acc[r][v] += s * wv[v];
      }
    }
  }
  alignas(32) T out[R][NV * lanes];
  std::memcpy(out, acc, sizeof(out));
  epi(first + skip, &out[skip][0], R - skip);
}

/// A whole row of `count` voxels; groups of R sized so that the accumulators and one weight row
/// fit the 32 vector registers of AVX-512VL (16 with AVX2 spill a little, still correct).
template <typename T, int NV, typename Epilogue>
void convRow(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t count,
             Epilogue& epi) {
  constexpr int R = NV <= 2 ? 8 : NV <= 3 ? 6 : NV <= 6 ? 4 : 2;
  if (count < R) {
    for (int64_t x = 0; x < count; ++x) convGroup<T, NV, 1>(in + x * stride, off, stride, cin, w, x, 0, epi);
    return;
  }
  int64_t x = 0;
  for (; x + R <= count; x += R) convGroup<T, NV, R>(in + x * stride, off, stride, cin, w, x, 0, epi);
  // The tail as one more full group ending at the row's end, of which only the voxels not done
  // yet are passed on: a group of one voxel runs ~R times slower per voxel (one FMA chain per
  // output vector), and the convolution's input is never written by the step, so recomputing
  // the overlap is exact.
  if (x < count) {
    const int64_t start = count - R;
    convGroup<T, NV, R>(in + start * stride, off, stride, cin, w, start, static_cast<int>(x - start), epi);
  }
}

/// convRow for an output of `width` values per voxel (a multiple of the lanes, ≤ kMaxWidth).
template <typename T, typename Epilogue>
void convRowDispatch(int64_t width, const T* in, const int64_t* off, int64_t stride, int cin, const T* w,
                     int64_t count, Epilogue& epi) {
  constexpr int lanes = Simd<T>::lanes;
  if (width % lanes != 0 || width > kMaxWidth)
    throw std::invalid_argument("fused primal-dual: output width " + std::to_string(width) + " is not supported");
  switch (width / lanes) {
#define SEMFUSE_CASE(n)                                                \
  case n:                                                              \
    if constexpr (n * lanes <= kMaxWidth)                              \
      return convRow<T, n>(in, off, stride, cin, w, count, epi);       \
    break;
    SEMFUSE_CASE(1) SEMFUSE_CASE(2) SEMFUSE_CASE(3) SEMFUSE_CASE(4) SEMFUSE_CASE(5) SEMFUSE_CASE(6)
    SEMFUSE_CASE(7) SEMFUSE_CASE(8) SEMFUSE_CASE(9) SEMFUSE_CASE(10) SEMFUSE_CASE(11) SEMFUSE_CASE(12)
    SEMFUSE_CASE(13) SEMFUSE_CASE(14) SEMFUSE_CASE(15) SEMFUSE_CASE(16) SEMFUSE_CASE(17) SEMFUSE_CASE(18)
    SEMFUSE_CASE(19) SEMFUSE_CASE(20) SEMFUSE_CASE(21) SEMFUSE_CASE(22) SEMFUSE_CASE(23) SEMFUSE_CASE(24)
#undef SEMFUSE_CASE
    default:
      break;
  }
  throw std::invalid_argument("fused primal-dual: output width " + std::to_string(width) + " is not supported");
}

/// The weight gradient of a 2×2×2 kernel over one row of `count` voxels: acc[d][i][o] +=
/// Σ_x a[x][o] · b[x + shift_d][i] for the 8 taps d (a: NV vectors read per voxel, `a_stride`
/// values apart; b: `cin` values per voxel; shift in values). For each tap and block of IB input
/// channels the IB × NV accumulators stay in registers over the row: a matrix product with a
/// huge inner dimension and a tiny output, which BLAS handles badly (it repacks the whole input
/// for each tap).
template <typename T, int NV>
void weightGradientRow(const T* a, int64_t a_stride, const T* b, int64_t cin, const int64_t* shift, int64_t count,
                       T* acc) {
  using vec = typename Simd<T>::vec;
  constexpr int lanes = Simd<T>::lanes;
  constexpr int IB = NV <= 2 ? 8 : NV <= 3 ? 6 : NV <= 5 ? 4 : NV <= 8 ? 2 : 1;
  constexpr int64_t width = NV * lanes;
  for (int d = 0; d < 8; ++d) {
    const T* bd = b + shift[d];
    for (int64_t i0 = 0; i0 < cin; i0 += IB) {
      const int ib = static_cast<int>(std::min<int64_t>(IB, cin - i0));
      vec s[IB][NV];
      for (int ii = 0; ii < IB; ++ii)
        for (int v = 0; v < NV; ++v)
          if (ii < ib) std::memcpy(&s[ii][v], acc + (d * cin + i0 + ii) * width + v * lanes, sizeof(vec));
          else s[ii][v] = vec{};
      for (int64_t x = 0; x < count; ++x) {
        vec av[NV];
        for (int v = 0; v < NV; ++v) std::memcpy(&av[v], a + x * a_stride + v * lanes, sizeof(vec));
        const T* bx = bd + x * cin + i0;
        if (ib == IB) {
          for (int ii = 0; ii < IB; ++ii)
            for (int v = 0; v < NV; ++v) s[ii][v] += bx[ii] * av[v];
        } else {
          for (int ii = 0; ii < ib; ++ii)
            for (int v = 0; v < NV; ++v) s[ii][v] += bx[ii] * av[v];
        }
      }
      for (int ii = 0; ii < ib; ++ii)
        for (int v = 0; v < NV; ++v) std::memcpy(acc + (d * cin + i0 + ii) * width + v * lanes, &s[ii][v], sizeof(vec));
    }
  }
}

/// weightGradientRow for `width` values of a per voxel (a multiple of the lanes, ≤ kMaxWidth).
template <typename T>
void weightGradientRowDispatch(int64_t width, const T* a, int64_t a_stride, const T* b, int64_t cin,
                               const int64_t* shift, int64_t count, T* acc) {
  constexpr int lanes = Simd<T>::lanes;
  switch (width / lanes) {
#define SEMFUSE_CASE(n)                                                          \
  case n:                                                                        \
    if constexpr (n * lanes <= kMaxWidth)                                        \
      return weightGradientRow<T, n>(a, a_stride, b, cin, shift, count, acc);    \
    break;
    SEMFUSE_CASE(1) SEMFUSE_CASE(2) SEMFUSE_CASE(3) SEMFUSE_CASE(4) SEMFUSE_CASE(5) SEMFUSE_CASE(6)
    SEMFUSE_CASE(7) SEMFUSE_CASE(8) SEMFUSE_CASE(9) SEMFUSE_CASE(10) SEMFUSE_CASE(11) SEMFUSE_CASE(12)
    SEMFUSE_CASE(13) SEMFUSE_CASE(14) SEMFUSE_CASE(15) SEMFUSE_CASE(16) SEMFUSE_CASE(17) SEMFUSE_CASE(18)
    SEMFUSE_CASE(19) SEMFUSE_CASE(20) SEMFUSE_CASE(21) SEMFUSE_CASE(22) SEMFUSE_CASE(23) SEMFUSE_CASE(24)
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
  const int64_t in = adjoint ? co : ci, out = adjoint ? ci : co, width = roundUpToLanes<T>(out);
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
