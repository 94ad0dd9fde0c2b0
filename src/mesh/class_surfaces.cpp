#include "mesh/class_surfaces.h"

#include "core/palette.h"
#include "mesh/marching_cubes.h"
#include "mesh/topology.h"

#include <stdexcept>

namespace semfuse::mesh {

namespace {

std::vector<int64_t> labelCounts(const core::LabelVolume& labels, int K) {
  std::vector<int64_t> counts(static_cast<size_t>(K), 0);
  for (uint8_t l : labels.labels)
    if (l < K) ++counts[l];
  return counts;
}

/// The most likely non-free class of a voxel (lowest data-term cost among classes).
int bestClass(const std::vector<float>& data_term, int64_t voxel, int K) {
  const float* f = &data_term[voxel * K];
  int best = 0;
  for (int l = 1; l < K - 1; ++l)
    if (f[l] < f[best]) best = l;
  return best;
}

}  // namespace

std::vector<ClassSurface> labelClassSurfaces(const core::LabelVolume& labels,
                                             const core::LabelSet& label_set) {
  const int K = label_set.numLabels();
  const std::vector<int64_t> counts = labelCounts(labels, K);
  std::vector<int> present;
  for (int l = 0; l < K - 1; ++l)
    if (counts[static_cast<size_t>(l)] > 0) present.push_back(l);
  std::vector<core::TriangleMesh> meshes = labelSurfaces(labels, present);
  std::vector<ClassSurface> out;
  for (size_t i = 0; i < present.size(); ++i) {
    ClassSurface s{present[i], std::move(meshes[i])};
    paint(s.mesh, core::labelColor(present[i], K - 1));
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<ClassSurface> probabilityClassSurfaces(const std::vector<float>& probabilities,
                                                   const core::LabelVolume& labels,
                                                   const core::LabelSet& label_set) {
  const int K = label_set.numLabels();
  const core::Grid& g = labels.grid;
  if (probabilities.size() != static_cast<size_t>(g.numVoxels()) * static_cast<size_t>(K))
    throw std::invalid_argument("probabilityClassSurfaces: probabilities do not match the grid and K");
  const std::vector<int64_t> counts = labelCounts(labels, K);
  std::vector<ClassSurface> out;
  std::vector<float> p(static_cast<size_t>(g.numVoxels()));
  for (int l = 0; l < K - 1; ++l) {
    if (counts[static_cast<size_t>(l)] == 0) continue;
    for (size_t v = 0; v < p.size(); ++v) p[v] = probabilities[v * K + l];
    ClassSurface s{l, probabilitySurface(p, g)};
    if (s.mesh.empty()) continue;
    paint(s.mesh, core::labelColor(l, K - 1));
    out.push_back(std::move(s));
  }
  return out;
}

core::TriangleMesh classColouredTsdfSurface(const core::TsdfVolume& tsdf,
                                            const std::vector<float>& data_term,
                                            const core::LabelSet& label_set,
                                            std::vector<int64_t>* edge_ids) {
  const int K = label_set.numLabels();
  return classColouredTsdfSurface(
      tsdf, [&](int64_t voxel) { return bestClass(data_term, voxel, K); }, label_set, edge_ids);
}

core::TriangleMesh classColouredTsdfSurface(const core::TsdfVolume& tsdf,
                                            const std::function<int(int64_t voxel)>& best_class,
                                            const core::LabelSet& label_set,
                                            std::vector<int64_t>* edge_ids) {
  const core::Grid& g = tsdf.grid;
  const int K = label_set.numLabels();
  std::vector<uint8_t> valid(tsdf.weight.size());
  for (size_t v = 0; v < valid.size(); ++v) valid[v] = tsdf.weight[v] > 0;
  core::TriangleMesh surface = marchingCubes(tsdf.tsdf, g, 0.f, &valid, edge_ids);
  surface.vertex_colors.resize(surface.vertices.size());
  for (size_t i = 0; i < surface.vertices.size(); ++i) {
    const Eigen::Vector3d c = g.worldToVoxel(surface.vertices[i].cast<double>());
    const Eigen::Vector3i n = c.array().round().cast<int>().max(0).min(g.dims.array() - 1);
    surface.vertex_colors[i] = core::labelColor(best_class(g.index(n.x(), n.y(), n.z())), K - 1);
  }
  return surface;
}

}  // namespace semfuse::mesh
