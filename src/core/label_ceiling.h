#pragma once
/// @file The largest class a label image holds, for the range checks every loaded frame gets.

#include "core/frame.h"

#include <algorithm>
#include <cstdint>

namespace semfuse::core {

/// The largest label + 1 of `labels`, 0 when every pixel is kNoLabel. Computed as the maximum of
/// label + 1, in which kNoLabel wraps to 0: a plain unsigned maximum, which vectorises (a select
/// on kNoLabel or an early exit does not) — it runs for every frame loaded and fused.
inline uint16_t labelCeiling(const LabelImage& labels) {
  static_assert(kNoLabel == 0xFFFF, "kNoLabel + 1 must wrap to 0");
  const uint16_t* p = labels.data();
  const size_t n = labels.storage().size();
  uint16_t top = 0;
  for (size_t i = 0; i < n; ++i) top = std::max(top, static_cast<uint16_t>(p[i] + 1));
  return top;
}

}  // namespace semfuse::core
