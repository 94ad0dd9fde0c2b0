#pragma once
/// @file Seeds derived from one user seed, so that every random choice is reproducible.

#include <cstdint>

namespace semfuse::core {

/// SplitMix64 (Steele, Lea & Flood 2014): a bijective mixer whose outputs for consecutive
/// inputs are decorrelated. Scenes, sensors, frames, crops and epochs each derive their own
/// engine's seed from the user's seed with it, so that any of them can be reproduced alone and
/// in any order.
constexpr uint64_t mixSeed(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace semfuse::core
