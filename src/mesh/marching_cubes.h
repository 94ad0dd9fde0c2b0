#pragma once
/// @file Marching cubes over scalar fields on a core::Grid.

#include "core/grid.h"
#include "core/label_volume.h"
#include "core/triangle_mesh.h"

#include <cstdint>
#include <vector>

namespace semfuse::mesh {

/// Extracts the iso-surface `field == iso` of a scalar field sampled at the voxel centres of
/// `grid` (x fastest). "Inside" is field < iso; triangles are counter-clockwise seen from the
/// outside (normals point towards increasing field). Vertices lie on grid edges, are shared
/// between cubes (an indexed mesh) and are in world coordinates. When `valid` is given, cubes
/// with any corner where valid == 0 are skipped (unobserved TSDF voxels). Ambiguous faces are
/// resolved the same way from both sides, so a closed level set gives a closed mesh.
/// `edge_ids`, when given, receives each vertex's grid edge: voxel index · 3 + axis of the edge
/// from that voxel towards +axis (how meshes of neighbouring boxes are welded).
core::TriangleMesh marchingCubes(const std::vector<float>& field, const core::Grid& grid,
                                 float iso, const std::vector<uint8_t>* valid = nullptr,
                                 std::vector<int64_t>* edge_ids = nullptr);

/// Watertight surface enclosing the voxels labelled `label`: marching cubes at 0.5 on the
/// label's indicator, padded by one voxel so the surface closes at the grid boundary.
core::TriangleMesh labelSurface(const core::LabelVolume& labels, int label);

/// labelSurface of each of `which`, in that order, sharing one padded indicator field (a float
/// per voxel of the grid, zeroed once instead of once per label).
std::vector<core::TriangleMesh> labelSurfaces(const core::LabelVolume& labels, const std::vector<int>& which);

/// Same, on a per-voxel probability (or u) of one label: the surface p = 0.5, padded with 0.
core::TriangleMesh probabilitySurface(const std::vector<float>& probability, const core::Grid& grid);

}  // namespace semfuse::mesh
