#pragma once
/// @file Bringing a result's volumes onto the ground truth's grid.

#include "core/grid.h"
#include "core/label_volume.h"

#include <vector>

namespace semfuse::eval {

/// Nearest-voxel resampling of `values` (one per voxel of `from`) onto `to`, which must have the
/// same voxel size (std::invalid_argument otherwise, naming both); voxels of `to` outside
/// `from` get `fill`. Origins are matched to the nearest whole voxel.
template <typename T>
std::vector<T> resampleToGrid(const std::vector<T>& values, const core::Grid& from,
                              const core::Grid& to, T fill);

/// 0 where `labels` holds a class, 1 where it is free (or unknown): the occupancy whose
/// surface the mesh metrics compare.
core::LabelVolume occupancy(const core::LabelVolume& labels, int free_label);

}  // namespace semfuse::eval
