#pragma once
/// @file Packing flag bytes into bit masks, eight at a time.

#include <cstdint>

namespace semfuse::fusion::internal {

/// Bit 0 of each of the eight bytes of `bytes` (little-endian: byte i is flag i), as bit i of
/// the result: in the product with kGather byte i's bit 0 lands on bit 56 + i, with no carries.
/// A loop over the flags, which GCC does not vectorise, costs several times as much.
inline uint8_t packFlags(uint64_t bytes) {
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "flag bytes are read as little-endian words");
  constexpr uint64_t kLow = 0x0101010101010101ull, kGather = 0x0102040810204080ull;
  return static_cast<uint8_t>(((bytes & kLow) * kGather) >> 56);
}

}  // namespace semfuse::fusion::internal
