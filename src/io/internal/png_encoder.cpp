#include "io/internal/png_encoder.h"

#include "io/internal/png_format.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>

namespace semfuse::io::internal {

namespace {

// The PNG specification: §11.2.2 IHDR, §9 filtering, §12.8 the filter heuristic (png_format.h
// for the chunks).
enum Filter : uint8_t { kNone = 0, kSub = 1, kUp = 2 };  // the filter types it chooses from
// libdeflate's level 2: about the speed of OpenCV's PNG writer (zlib level 1, RLE), with the
// simulator's depth and label frames 19 % and 47 % smaller (docs/benchmarks.md).
constexpr int kCompressionLevel = 2;

void appendChunk(const char type[4], const uint8_t* data, size_t size, std::vector<uint8_t>* out) {
  const size_t start = out->size();
  out->resize(start + 8 + size + 4);
  uint8_t* chunk = out->data() + start;
  writeBigEndian32(static_cast<uint32_t>(size), chunk);
  std::memcpy(chunk + 4, type, 4);
  if (size > 0) std::memcpy(chunk + 8, data, size);
  writeBigEndian32(chunkCrc(chunk + 4, size), chunk + 8 + size);
}

/// The predictor of `filter` from the bytes left (a) and above (b) of a byte.
template <Filter kFilter>
inline int predict(int a, int b) {
  if constexpr (kFilter == kSub) return a;
  if constexpr (kFilter == kUp) return b;
  return 0;
}

/// Filters `row` (its bytes, `bpp` per pixel; `prior` the row above, zeros for the first) into
/// `out`; returns the sum of the output bytes taken as signed (§12.8). One loop per filter
/// type, so that each vectorises.
template <Filter kFilter>
uint64_t filterRow(const uint8_t* row, const uint8_t* prior, size_t n, size_t bpp, uint8_t* out) {
  const size_t head = std::min(n, bpp);  // the first pixel: nothing to its left
  for (size_t i = 0; i < head; ++i) out[i] = static_cast<uint8_t>(row[i] - predict<kFilter>(0, prior[i]));
  for (size_t i = head; i < n; ++i) out[i] = static_cast<uint8_t>(row[i] - predict<kFilter>(row[i - bpp], prior[i]));
  uint64_t cost = 0;
  for (size_t i = 0; i < n; ++i) cost += static_cast<uint64_t>(std::abs(int(static_cast<int8_t>(out[i]))));
  return cost;
}

using RowFilter = uint64_t (*)(const uint8_t*, const uint8_t*, size_t, size_t, uint8_t*);
constexpr RowFilter kRowFilters[3] = {filterRow<kNone>, filterRow<kSub>, filterRow<kUp>};

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

/// One compressor per thread: images are written on several threads at once.
libdeflate_compressor* threadCompressor() {
  thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> c(libdeflate_alloc_compressor(kCompressionLevel));
  return c.get();
}

}  // namespace

std::vector<uint8_t> encodePng(const PngPixels& p) {
  if (!p.data || p.width <= 0 || p.height <= 0)
    throw std::invalid_argument("encodePng: empty image");
  if (!((p.channels == 1 && (p.bits == 8 || p.bits == 16)) || (p.channels == 3 && p.bits == 8)))
    throw std::invalid_argument("encodePng: " + std::to_string(p.channels) + " channel(s) of " +
                                std::to_string(p.bits) + " bits; expected grey 8/16 or RGB 8");
  const int bpp = p.channels * p.bits / 8;
  const size_t row_bytes = size_t(p.width) * bpp;
  // Each row as the file stores it (16-bit samples big-endian), then its filter byte and the
  // filtered bytes.
  const size_t raw_size = (row_bytes + 1) * size_t(p.height);
  // Not zero-filled: every byte is written below.
  const std::unique_ptr<uint8_t[]> raw(new uint8_t[raw_size]);
  std::vector<uint8_t> row(row_bytes), prior(row_bytes, 0), best(row_bytes), trial(row_bytes);
  const uint8_t* src = static_cast<const uint8_t*>(p.data);
  for (int y = 0; y < p.height; ++y) {
    const uint8_t* in = src + size_t(y) * row_bytes;
    if (p.bits == 16) {
      for (size_t i = 0; i < row_bytes; i += 2) {
        uint16_t v;
        std::memcpy(&v, in + i, 2);
        row[i] = uint8_t(v >> 8);
        row[i + 1] = uint8_t(v);
      }
    } else {
      std::memcpy(row.data(), in, row_bytes);
    }
    int chosen = kNone;
    uint64_t lowest = kRowFilters[kNone](row.data(), prior.data(), row_bytes, size_t(bpp), best.data());
    for (const int f : {kSub, kUp}) {
      const uint64_t cost = kRowFilters[f](row.data(), prior.data(), row_bytes, size_t(bpp), trial.data());
      if (cost < lowest) {
        lowest = cost;
        chosen = f;
        best.swap(trial);
      }
    }
    uint8_t* out = raw.get() + size_t(y) * (row_bytes + 1);
    out[0] = static_cast<uint8_t>(chosen);
    std::memcpy(out + 1, best.data(), row_bytes);
    prior.swap(row);
  }

  libdeflate_compressor* compressor = threadCompressor();
  if (!compressor) throw std::bad_alloc();
  const size_t bound = libdeflate_zlib_compress_bound(compressor, raw_size);
  const std::unique_ptr<uint8_t[]> idat(new uint8_t[bound]);
  const size_t idat_size = libdeflate_zlib_compress(compressor, raw.get(), raw_size, idat.get(), bound);
  if (idat_size == 0) throw std::runtime_error("encodePng: deflate failed");

  std::vector<uint8_t> png(kPngSignature, kPngSignature + sizeof kPngSignature);
  png.reserve(png.size() + 25 + idat_size + 12 + 12);
  uint8_t ihdr[13];
  writeBigEndian32(static_cast<uint32_t>(p.width), ihdr);
  writeBigEndian32(static_cast<uint32_t>(p.height), ihdr + 4);
  ihdr[8] = static_cast<uint8_t>(p.bits);
  ihdr[9] = p.channels == 1 ? 0 : 2;  // colour type: greyscale, truecolour
  ihdr[10] = ihdr[11] = ihdr[12] = 0;  // deflate, adaptive filtering, not interlaced
  appendChunk("IHDR", ihdr, sizeof ihdr, &png);
  appendChunk("IDAT", idat.get(), idat_size, &png);
  appendChunk("IEND", nullptr, 0, &png);
  return png;
}

}  // namespace semfuse::io::internal
