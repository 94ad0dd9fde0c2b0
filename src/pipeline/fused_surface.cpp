#include "pipeline/fused_surface.h"

#include "mesh/chunked_surface.h"

namespace semfuse::pipeline {

core::TriangleMesh fusedTsdfSurface(const fusion::MultiSensorFuser& fuser, const core::LabelSet& labels) {
  // 64³-voxel chunks: small enough to be cheap to cut from the blocks, large enough that few
  // vertices sit on chunk faces. Voxels outside a bounding grid were never fused (weight 0), so
  // no cube there is meshed and the mesh is the bounding grid's.
  constexpr int kChunkBlocks = 8;
  return mesh::chunkedClassColouredTsdfSurface(
      fuser.lattice(), fuser.surfaceChunks(kChunkBlocks), kChunkBlocks * core::kBlockSide,
      [&](const core::Grid& box) {
        auto [tsdf, data_term] = fuser.fusedBox(box);
        return mesh::SurfaceChunk{std::move(tsdf), std::move(data_term)};
      },
      labels);
}

}  // namespace semfuse::pipeline
