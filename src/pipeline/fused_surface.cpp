#include "pipeline/fused_surface.h"

#include "fusion/labelling.h"
#include "mesh/chunked_surface.h"

namespace semfuse::pipeline {

core::TriangleMesh fusedTsdfSurface(const fusion::MultiSensorFuser& fuser, const core::LabelSet& labels) {
  // 64³-voxel chunks: small enough to be cheap to cut from the blocks, large enough that few
  // vertices sit on chunk faces. Voxels outside a bounding grid were never fused (weight 0), so
  // no cube there is meshed and the mesh is the bounding grid's.
  // A vertex's colour reads the data term of its one voxel from the blocks: cutting each chunk's
  // whole data term (K floats a voxel, 14 MB of fresh memory for 65³ voxels and 13 labels)
  // cost more than the meshing.
  constexpr int kChunkBlocks = 8;
  std::vector<const core::BlockVolume*> sensors;
  for (size_t s = 0; s < fuser.numSensors(); ++s) sensors.push_back(&fuser.blocks(s));
  return mesh::chunkedClassColouredTsdfSurface(
      fuser.lattice(), fuser.surfaceChunks(kChunkBlocks), kChunkBlocks * core::kBlockSide,
      [&](const core::Grid& box) {
        const Eigen::Vector3i lo = fuser.lattice().offsetOf(box);
        return mesh::SurfaceChunk{fuser.fusedTsdf(box), [&sensors, lo, box](int64_t v) {
                                    return fusion::uniformBestClass(sensors, lo + box.coords(v));
                                  }};
      },
      labels);
}

}  // namespace semfuse::pipeline
