#pragma once
/// @file Ground-truth label volumes from the solid geometry of a Scene.

#include "core/label_volume.h"
#include "sim/scene.h"

namespace semfuse::sim {

/// Labels at voxel centres: the class of the first solid containing the centre (furniture
/// occupied throughout, interiors included); structure solids (floor, ceiling, walls) only
/// within `structure_depth_m` of the room's air, unknown deeper inside; free in the room's air;
/// unknown outside the room. Voxels whose cube straddles a surface are decided by plain majority
/// over `supersample`³ samples inside the voxel (≈ the label at the centre, the convention of
/// fusion and of marching cubes at 0.5); a part thinner than a voxel that would vanish that way
/// (no face neighbour holds its class) is kept where it fills at least a third of a voxel.
/// Scenes of a user's mesh (scene.objects) follow the same conventions with closed objects in
/// place of solids and the mesh's bounding box as the air (sim/internal/mesh_ground_truth.h).
core::LabelVolume sceneGroundTruth(const Scene& scene, const core::Grid& grid,
                                   int supersample = 3, double structure_depth_m = 0.15);

}  // namespace semfuse::sim
