#pragma once
/// @file The register-blocked 2×2×2 convolution rows the fused primal-dual solver is built from
/// (its forward iteration and its reverse pass), for float and double. Internal (includes
/// LibTorch, for packing weights and the thread count).
///
/// A volume is stored channels-last with a one-voxel zero halo, so that every tap of a kernel
/// reads inside the buffer without bounds checks; kernels are packed so that one tap and input
/// channel is a contiguous row of output channels, padded as packedWidth says.

#include <torch/torch.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::nn::internal::fused {

/// The vector registers the kernels use: 64, 32 and 16 bytes of T.
template <typename T>
struct Simd {
  static constexpr int wide = 64 / sizeof(T), mid = 32 / sizeof(T), narrow = 16 / sizeof(T);
};

/// Output widths up to 96 values (3K ≤ 96: K ≤ 32); the projection works in groups of 8 labels.
constexpr int kMaxWidth = 96;
constexpr int kMaxLabels = 32;

/// n output values per voxel as the kernels pack them: rounded up to 4, then to a whole
/// 64-byte register where more than a 32-byte one would be left over. For floats, K = 12
/// labels become one register of 16 (four lanes of zero weights) instead of 8 + 4, and their
/// 3K = 36 dual components 16 + 16 + 4: the fewest FMAs per input value where 512-bit FMAs
/// run at full rate, and never more 256-bit halves than the tightest packing where they are
/// split in two.
template <typename T>
int64_t packedWidth(int64_t n) {
  const int64_t four = (n + 3) / 4 * 4;
  return four % Simd<T>::wide > Simd<T>::mid ? (four + Simd<T>::wide - 1) / Simd<T>::wide * Simd<T>::wide : four;
}

/// W values of T held in vector registers: as many 64-byte vectors as fit, then at most one
/// 32-byte and one 16-byte vector (W = 36 floats: 16 + 16 + 4; W = 24: 16 + 8). GCC's vector
/// extension lowers them to whatever the target has. Why not 32-byte vectors only: where
/// 512-bit FMAs run at the rate of 256-bit ones (AMD Zen 5, Intel's server cores), the 36-wide
/// dual kernel and weight gradient take 3 FMAs per input value instead of 5; where they are
/// split in two (Zen 4) the count of 256-bit halves is the same either way.
template <typename T, int W>
struct Lanes {
  typedef T wide __attribute__((vector_size(64)));
  typedef T mid __attribute__((vector_size(32)));
  typedef T narrow __attribute__((vector_size(16)));
  static constexpr int kWide = Simd<T>::wide, kMid = Simd<T>::mid, kNarrow = Simd<T>::narrow;
  static constexpr int whole = W / kWide;
  static constexpr bool has_mid = W % kWide >= kMid;
  static constexpr bool has_narrow = W % kMid != 0;
  static constexpr int registers = whole + (has_mid ? 1 : 0) + (has_narrow ? 1 : 0);
  static_assert(W % 4 == 0 && (W % kMid == 0 || W % kMid == kNarrow), "unsupported width");

  wide w[whole > 0 ? whole : 1];
  mid m;
  narrow n;

  void zero() {
    for (int v = 0; v < whole; ++v) w[v] = wide{};
    if constexpr (has_mid) m = mid{};
    if constexpr (has_narrow) n = narrow{};
  }
  void load(const T* p) {
    for (int v = 0; v < whole; ++v) std::memcpy(&w[v], p + v * kWide, sizeof(wide));
    if constexpr (has_mid) std::memcpy(&m, p + whole * kWide, sizeof(mid));
    if constexpr (has_narrow) std::memcpy(&n, p + whole * kWide + (has_mid ? kMid : 0), sizeof(narrow));
  }
  void store(T* p) const {
    for (int v = 0; v < whole; ++v) std::memcpy(p + v * kWide, &w[v], sizeof(wide));
    if constexpr (has_mid) std::memcpy(p + whole * kWide, &m, sizeof(mid));
    if constexpr (has_narrow) std::memcpy(p + whole * kWide + (has_mid ? kMid : 0), &n, sizeof(narrow));
  }
  /// Keeps the values in registers: otherwise GCC folds each use of a row loaded once (the
  /// weights) into a memory operand of its FMA, and a loop of R·registers FMAs becomes bound by
  /// its R + R·registers loads.
  void pin() {
    for (int v = 0; v < whole; ++v) __asm__("" : "+v"(w[v]));
    if constexpr (has_mid) __asm__("" : "+v"(m));
    if constexpr (has_narrow) __asm__("" : "+v"(n));
  }
  /// this += s · x
  void fma(T s, const Lanes& x) {
    for (int v = 0; v < whole; ++v) w[v] += s * x.w[v];
    if constexpr (has_mid) m += s * x.m;
    if constexpr (has_narrow) n += s * x.n;
  }
};

/// R consecutive voxels of a row of the 2×2×2 convolution: out[r][o] = Σ_d Σ_j w[d][j][o] ·
/// in[r·stride + off[d] + j] for W outputs o, with the accumulators in registers; then
/// epi(first + skip, out[skip], R − skip) for the voxels from `skip` on.
template <typename T, int W, int R, typename Epilogue>
inline void convGroup(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t first,
                      int skip, Epilogue& epi) {
  Lanes<T, W> acc[R];
  for (int r = 0; r < R; ++r) acc[r].zero();
  for (int d = 0; d < 8; ++d) {
    const T* p = in + off[d];
    const T* wd = w + int64_t(d) * cin * W;
    for (int j = 0; j < cin; ++j) {
      Lanes<T, W> wv;
      wv.load(wd + j * W);
      wv.pin();
      for (int r = 0; r < R; ++r) acc[r].fma(p[r * stride + j], wv);
    }
  }
  alignas(64) T out[R][W];
  for (int r = 0; r < R; ++r) acc[r].store(&out[r][0]);
  epi(first + skip, &out[skip][0], R - skip);
}

/// A whole row of `count` voxels; groups of R sized so that the accumulators and one weight row
/// fit the 32 vector registers of AVX-512VL (16 with AVX2 spill a little, still correct).
template <typename T, int W, typename Epilogue>
void convRow(const T* in, const int64_t* off, int64_t stride, int cin, const T* w, int64_t count,
             Epilogue& epi) {
  constexpr int NR = Lanes<T, W>::registers;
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

/// The widths the kernels are compiled for: packedWidth values up to kMaxWidth.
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
  constexpr int NR = Lanes<T, W>::registers;
  constexpr int IB = NR <= 2 ? 8 : NR <= 3 ? 6 : NR <= 5 ? 4 : NR <= 8 ? 2 : 1;
  for (int d = 0; d < 8; ++d) {
    const T* bd = b + shift[d];
    for (int64_t i0 = 0; i0 < cin; i0 += IB) {
      const int ib = static_cast<int>(std::min<int64_t>(IB, cin - i0));
      Lanes<T, W> s[IB];
      for (int ii = 0; ii < IB; ++ii) {
        if (ii < ib) s[ii].load(acc + (d * cin + i0 + ii) * W);
        else s[ii].zero();
      }
      auto accumulate = [&](int n) {
        for (int64_t x = 0; x < count; ++x) {
          Lanes<T, W> av;
          av.load(a + x * a_stride);
          const T* bx = bd + x * cin + i0;
          for (int ii = 0; ii < n; ++ii) s[ii].fma(bx[ii], av);
        }
      };
      if (ib == IB) accumulate(IB);  // a constant trip count: the inner loops unroll
      else accumulate(ib);
      for (int ii = 0; ii < ib; ++ii) s[ii].store(acc + (d * cin + i0 + ii) * W);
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
