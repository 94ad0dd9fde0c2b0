#pragma once
/// @file Bringing a result's volumes onto the ground truth's grid.

#include "core/grid.h"
#include "core/label_volume.h"

#include <vector>

namespace semfuse::eval {

/// Nearest-voxel resampling of `values` (one per voxel of `from`) onto `to`: each voxel of `to`
/// takes the value of the `from` voxel nearest to its centre (any two voxel sizes: a 5 cm
/// prediction scored on a 2 cm ground truth); voxels of `to` outside `from` get `fill`. With equal
/// voxel sizes, origins are matched to the nearest whole voxel. Throws std::invalid_argument for
/// a size mismatch of `values`.
template <typename T>
std::vector<T> resampleToGrid(const std::vector<T>& values, const core::Grid& from,
                              const core::Grid& to, T fill);

/// 0 where `labels` holds a class, 1 where it is free (or unknown): the occupancy whose
/// surface the mesh metrics compare.
core::LabelVolume occupancy(const core::LabelVolume& labels, int free_label);

}  // namespace semfuse::eval
