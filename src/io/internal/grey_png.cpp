#include "io/internal/grey_png.h"

#include "io/internal/png_format.h"

#include <libdeflate.h>

#if defined(__SSE2__)
#include <tmmintrin.h>
#endif

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

namespace semfuse::io::internal {

namespace {

// The PNG specification: §11.2.2 IHDR, §9 filtering (png_format.h for the chunks).
constexpr uint32_t kMaxSide = 1u << 15;  // far beyond any depth camera; keeps sizes small

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// One decompressor per thread: frames are decoded on several threads at once.
libdeflate_decompressor* threadDecompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> d(libdeflate_alloc_decompressor());
  return d.get();
}

/// Reverses the Sub filter: a running sum (mod 256) of every bpp-th byte. For one- and
/// two-byte pixels — every grey PNG — 16 bytes at a time: a prefix sum inside the vector by
/// shifted adds, plus the previous vector's last pixel, broadcast from the register (read back
/// from the row just stored, it waited on the store every vector: half the decoder's time
/// outside inflation). The byte loop was bound by its chain of dependent additions (each byte
/// waits for the one bpp before it).
void unfilterSub(uint8_t* row, size_t n, size_t bpp) {
  size_t x = bpp;
#if defined(__SSSE3__)
  if (bpp == 1 || bpp == 2) {
    // Byte i of the broadcast: the last pixel's byte i % bpp.
    const __m128i last_pixel = bpp == 1 ? _mm_set1_epi8(15) : _mm_set1_epi16(0x0f0e);
    __m128i carry = _mm_setzero_si128();  // the last reconstructed pixel, in every lane
    for (x = 0; x + 16 <= n; x += 16) {
      __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
      if (bpp == 1) v = _mm_add_epi8(v, _mm_slli_si128(v, 1));
      v = _mm_add_epi8(v, _mm_slli_si128(v, 2));
      v = _mm_add_epi8(v, _mm_slli_si128(v, 4));
      v = _mm_add_epi8(v, _mm_slli_si128(v, 8));
      v = _mm_add_epi8(v, carry);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(row + x), v);
      carry = _mm_shuffle_epi8(v, last_pixel);
    }
    x = std::max(x, bpp);
  }
#endif
  for (; x < n; ++x) row[x] = uint8_t(row[x] + row[x - bpp]);
}

/// Reverses one row's filter (§9.2) in place: `row` holds the filtered bytes, `prev` the
/// previous row's reconstructed bytes (zeros for the first row); bpp bytes per pixel.
bool unfilterRow(int filter, uint8_t* row, const uint8_t* prev, size_t n, size_t bpp) {
  switch (filter) {
    case 0:  // None
      return true;
    case 1:  // Sub
      unfilterSub(row, n, bpp);
      return true;
    case 2:  // Up
      for (size_t x = 0; x < n; ++x) row[x] = uint8_t(row[x] + prev[x]);
      return true;
    case 3:  // Average
      for (size_t x = 0; x < bpp; ++x) row[x] = uint8_t(row[x] + (prev[x] >> 1));
      for (size_t x = bpp; x < n; ++x) row[x] = uint8_t(row[x] + ((unsigned(row[x - bpp]) + prev[x]) >> 1));
      return true;
    case 4:  // Paeth
      for (size_t x = 0; x < bpp; ++x) row[x] = uint8_t(row[x] + prev[x]);  // a = c = 0: picks b
      for (size_t x = bpp; x < n; ++x) {
        const int a = row[x - bpp], b = prev[x], c = prev[x - bpp];
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        row[x] = uint8_t(row[x] + (pa <= pb && pa <= pc ? a : pb <= pc ? b : c));
      }
      return true;
    default:
      return false;
  }
}

}  // namespace

cv::Mat decodeGreyPng(const uint8_t* data, size_t size) {
  if (size < 8 + 25 || std::memcmp(data, kPngSignature, 8) != 0) return {};
  uint32_t width = 0, height = 0;
  int bit_depth = 0;
  std::vector<uint8_t> compressed;
  bool header = false, end = false;
  for (size_t at = 8; at + 12 <= size && !end;) {
    const uint32_t length = readBigEndian32(data + at);
    if (length > size - at - 12) return {};  // truncated
    const uint8_t* type = data + at + 4;
    const uint8_t* body = data + at + 8;
    const bool critical = (type[0] & 0x20) == 0;
    if (critical && readBigEndian32(body + length) != chunkCrc(type, length)) return {};
    if (std::memcmp(type, "IHDR", 4) == 0) {
      if (header || length != 13) return {};
      width = readBigEndian32(body);
      height = readBigEndian32(body + 4);
      bit_depth = body[8];
      // Grey (colour type 0), deflate, adaptive filtering, not interlaced.
      if (body[9] != 0 || body[10] != 0 || body[11] != 0 || body[12] != 0) return {};
      if ((bit_depth != 8 && bit_depth != 16) || width == 0 || height == 0 || width > kMaxSide || height > kMaxSide)
        return {};
      header = true;
    } else if (!header) {
      return {};  // IHDR must come first
    } else if (std::memcmp(type, "IDAT", 4) == 0) {
      compressed.insert(compressed.end(), body, body + length);
    } else if (std::memcmp(type, "IEND", 4) == 0) {
      end = true;
    } else if (critical || std::memcmp(type, "tRNS", 4) == 0) {
      return {};  // a palette or an unknown critical chunk; transparency makes OpenCV add alpha
    }
    at += 12 + size_t(length);
  }
  if (!end || compressed.empty()) return {};

  const size_t bpp = size_t(bit_depth / 8);
  const size_t stride = size_t(width) * bpp;
  // Not value-initialised: inflation writes every byte (checked); clearing it first wrote a
  // 640×480 16-bit frame's 0.6 MB once more for nothing.
  const size_t raw_size = size_t(height) * (stride + 1);
  const std::unique_ptr<uint8_t[]> raw(new uint8_t[raw_size]);
  size_t produced = 0;
  if (libdeflate_zlib_decompress(threadDecompressor(), compressed.data(), compressed.size(), raw.get(), raw_size,
                                 &produced) != LIBDEFLATE_SUCCESS ||
      produced != raw_size)
    return {};

  cv::Mat out(int(height), int(width), bit_depth == 8 ? CV_8UC1 : CV_16UC1);
  const std::vector<uint8_t> zeros(stride, 0);
  const uint8_t* prev = zeros.data();
  for (uint32_t y = 0; y < height; ++y) {
    uint8_t* row = raw.get() + size_t(y) * (stride + 1);
    if (!unfilterRow(row[0], row + 1, prev, stride, bpp)) return {};
    prev = row + 1;
    if (bit_depth == 8) {
      std::memcpy(out.ptr<uint8_t>(int(y)), row + 1, stride);
    } else {  // PNG samples are big-endian
      uint16_t* dst = out.ptr<uint16_t>(int(y));
      const uint8_t* src = row + 1;
      for (uint32_t x = 0; x < width; ++x) dst[x] = uint16_t((src[2 * x] << 8) | src[2 * x + 1]);
    }
  }
  return out;
}

}  // namespace semfuse::io::internal
