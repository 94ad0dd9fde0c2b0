#pragma once
/// @file Entry of the procedural room generator (docs/method.md §8); scene.cpp adds the mesh.

#include <cstdint>

#include "sim/scene.h"

namespace semfuse::sim::internal {

/// Classes, materials, solids (furniture first, then structure) and footprint of a random
/// room; the mesh is left empty.
Scene buildRoomSolids(uint64_t seed, const SceneOptions& options);

}  // namespace semfuse::sim::internal
