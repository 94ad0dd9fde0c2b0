#pragma once
/// @file Inside tests of closed mesh objects by ray parity, shared by the ground truth of mesh
/// scenes (whole rows of samples per ray) and by sim::enclosingObject (one point).

#include "sim/scene.h"

#include <cstdint>
#include <utility>
#include <vector>

namespace semfuse::sim::internal {

/// Where a ray is inside one closed object: [enter, exit) in the ray's parameter.
struct InsideSpan {
  float enter, exit;
  uint32_t object;
};

/// The spans of a ray (starting outside every object) from its hits (t, triangle), nearest
/// first: each closed object's hits paired in order; an unpaired last hit (a ray grazing a
/// degenerate spot) is dropped. Hits of open objects are ignored.
std::vector<InsideSpan> insideSpans(const Scene& scene,
                                    const std::vector<std::pair<float, uint32_t>>& hits);

/// The lowest-numbered object whose span contains t, or −1.
int objectAt(const std::vector<InsideSpan>& spans, float t);

/// Majority of three answers; when all differ, the first.
inline int voteOfThree(int a, int b, int c) { return (a == b || a == c) ? a : (b == c ? b : a); }

}  // namespace semfuse::sim::internal
