#pragma once
/// @file The class-coloured TSDF surface of a scene too large for one dense volume, meshed box by
/// box from sparse voxel blocks and welded into one indexed mesh.

#include "core/label_set.h"
#include "core/triangle_mesh.h"
#include "core/tsdf_volume.h"
#include "core/voxel_blocks.h"

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace semfuse::mesh {

/// What a chunk of the scene holds: its fused TSDF on the box, and each voxel's class of lowest
/// data-term cost (by index in the box), asked only at the vertices' nearest voxels.
struct SurfaceChunk {
  core::TsdfVolume tsdf;
  std::function<int(int64_t voxel)> best_class;
};
/// Reads the lattice box `grid` of the scene (voxels outside what was fused: weight 0).
using ChunkReader = std::function<SurfaceChunk(const core::Grid& grid)>;

/// classColouredTsdfSurface of the whole scene, read in chunks: the cubes whose lowest voxel lies
/// in [lo, lo + chunk_voxels) for each lower corner `lo` in `chunks` (lattice voxels), each chunk
/// read with one voxel more per axis, its vertices on the chunk faces welded with the
/// neighbours' by grid edge. For chunks covering every cube of a dense grid the mesh equals the
/// dense one's (vertices and triangles, up to order and float rounding of the positions).
/// Chunks are meshed in parallel; the output does not depend on the thread count. Throws
/// std::invalid_argument when the chunks span more than 2²⁰ voxels on an axis.
core::TriangleMesh chunkedClassColouredTsdfSurface(const core::VoxelLattice& lattice,
                                                   const std::vector<Eigen::Vector3i>& chunks, int chunk_voxels,
                                                   const ChunkReader& read, const core::LabelSet& label_set);

}  // namespace semfuse::mesh
