#pragma once
/// @file What the PNG reader (grey_png.h) and writer (png_encoder.h) share of the format: the
/// PNG specification (ISO/IEC 15948, W3C PNG 2nd edition), §5 datastream and chunk layout.

#include <libdeflate.h>

#include <cstddef>
#include <cstdint>

namespace semfuse::io::internal {

inline constexpr uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

inline uint32_t readBigEndian32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

inline void writeBigEndian32(uint32_t v, uint8_t* p) {
  p[0] = uint8_t(v >> 24);
  p[1] = uint8_t(v >> 16);
  p[2] = uint8_t(v >> 8);
  p[3] = uint8_t(v);
}

/// A chunk's CRC: over its type and data, which lie side by side (`length` data bytes).
inline uint32_t chunkCrc(const uint8_t* type_and_data, size_t length) {
  return uint32_t(libdeflate_crc32(0, type_and_data, length + 4));
}

}  // namespace semfuse::io::internal
