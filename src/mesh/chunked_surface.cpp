#include "mesh/chunked_surface.h"

#include "mesh/class_surfaces.h"

#include <stdexcept>
#include <unordered_map>

namespace semfuse::mesh {

core::TriangleMesh chunkedClassColouredTsdfSurface(const core::VoxelLattice& lattice,
                                                   const std::vector<Eigen::Vector3i>& chunks, int chunk_voxels,
                                                   const ChunkReader& read, const core::LabelSet& label_set) {
  core::TriangleMesh out;
  if (chunks.empty()) return out;
  if (chunk_voxels < 1) throw std::invalid_argument("chunkedClassColouredTsdfSurface: chunk size must be positive");
  Eigen::Vector3i origin = chunks[0], extent = chunks[0];
  for (const auto& c : chunks) {
    origin = origin.cwiseMin(c);
    extent = extent.cwiseMax(c);
  }
  constexpr int kBits = 20;
  if (((extent - origin).array() + chunk_voxels + 1 >= (1 << kBits)).any())
    throw std::invalid_argument("chunkedClassColouredTsdfSurface: the scene spans more than 2^20 voxels on an axis");

  // Mesh every chunk on its own, keeping each vertex's grid edge.
  const int side = chunk_voxels + 1;
  std::vector<core::TriangleMesh> meshes(chunks.size());
  std::vector<std::vector<int64_t>> edges(chunks.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (size_t c = 0; c < chunks.size(); ++c) {
    const core::Grid grid = lattice.box(chunks[c], (chunks[c].array() + side).matrix());
    const SurfaceChunk chunk = read(grid);
    meshes[c] = classColouredTsdfSurface(chunk.tsdf, chunk.best_class, label_set, &edges[c]);
  }

  // Weld in chunk order. Only a vertex on a chunk face (a coordinate other than its edge's axis
  // at 0 or chunk_voxels) can be shared; it is found by its edge in scene-wide coordinates.
  std::unordered_map<uint64_t, int32_t> seam;
  for (size_t c = 0; c < chunks.size(); ++c) {
    const core::TriangleMesh& m = meshes[c];
    std::vector<int32_t> index(m.vertices.size());
    const Eigen::Vector3i rel = chunks[c] - origin;
    for (size_t v = 0; v < m.vertices.size(); ++v) {
      const int64_t edge = edges[c][v];
      const int axis = static_cast<int>(edge % 3);
      const int64_t voxel = edge / 3;
      const Eigen::Vector3i ijk(static_cast<int>(voxel % side), static_cast<int>((voxel / side) % side),
                                static_cast<int>(voxel / (int64_t(side) * side)));
      bool on_face = false;
      for (int a = 0; a < 3; ++a)
        if (a != axis && (ijk[a] == 0 || ijk[a] == chunk_voxels)) on_face = true;
      const auto append = [&] {
        out.vertices.push_back(m.vertices[v]);
        out.vertex_colors.push_back(m.vertex_colors[v]);
        return static_cast<int32_t>(out.vertices.size() - 1);
      };
      if (!on_face) {
        index[v] = append();
        continue;
      }
      const Eigen::Vector3i g = rel + ijk;
      const uint64_t key = (uint64_t(g.x()) | (uint64_t(g.y()) << kBits) | (uint64_t(g.z()) << (2 * kBits))) * 3 +
                           static_cast<uint64_t>(axis);
      const auto [it, inserted] = seam.try_emplace(key, 0);
      if (inserted) it->second = append();
      index[v] = it->second;
    }
    for (const Eigen::Vector3i& t : m.triangles) out.triangles.emplace_back(index[t.x()], index[t.y()], index[t.z()]);
  }
  return out;
}

}  // namespace semfuse::mesh
