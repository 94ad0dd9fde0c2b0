#pragma once
/// @file The voxel decision shared by the ground truth of generated rooms and of user meshes:
/// a majority over samples inside the voxel, and the rescue of parts thinner than a voxel.

#include "core/grid.h"

#include <array>
#include <cstdint>
#include <vector>

namespace semfuse::sim::internal {

struct VoxelVote {
  uint8_t label = 0;
  /// A class that holds a third of the voxel but lost the vote (or kUnknownLabel): a part
  /// thinner than a voxel, split across two, that rescueThinParts may keep.
  uint8_t rescue_class;
  uint16_t rescue_count = 0;
};

/// Plain majority over `samples` labels counted in `counts` (ties: occupied classes before free
/// space before unknown). For a boundary this equals "the label at the voxel centre" up to the
/// sampling — the convention fusion (sd at the centre) and marching cubes at 0.5 share, so that
/// observed voxels of a perfect sensor agree with the ground truth.
VoxelVote voteSamples(const std::array<uint16_t, 256>& counts, int samples, uint8_t free_label);

/// A rescue candidate takes its class only when no face neighbour already carries it by
/// majority — true for a part that would otherwise vanish, false along the surface of a thick
/// object (whose inner neighbour holds the class), so surfaces do not grow — and, of two
/// neighbouring candidates of one class (a part split across them), only the one holding more
/// of it takes it (both on a tie): the part survives as one, at most two voxel layers.
void rescueThinParts(const core::Grid& grid, const std::vector<uint8_t>& rescue_class,
                     const std::vector<uint16_t>& rescue_count, std::vector<uint8_t>& labels);

}  // namespace semfuse::sim::internal
