#pragma once
/// @file Ground truth of a scene made from a user's mesh (sim::sceneGroundTruth dispatches here).

#include "core/label_volume.h"
#include "sim/scene.h"

namespace semfuse::sim::internal {

/// Labels at voxel centres, with generated rooms' conventions: closed objects occupied
/// throughout (first in scene order wins), open surfaces in the voxel layer just behind them (against
/// their normal, the side fusion marks occupied), free inside
/// the air (the mesh's bounding box) elsewhere, unknown outside it; structure objects
/// (ceiling, floor, wall) only within `structure_depth_m` of a voxel that is neither structure
/// nor unknown. Voxels that a triangle cuts (or that straddle the air's boundary) take the
/// majority of `supersample`³ samples with the thin-part rescue; the others are uniform.
core::LabelVolume meshGroundTruth(const Scene& scene, const core::Grid& grid, int supersample,
                                  double structure_depth_m);

}  // namespace semfuse::sim::internal
