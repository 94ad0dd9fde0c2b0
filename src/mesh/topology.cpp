#include "mesh/topology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

namespace semfuse::mesh {

bool isWatertight(const core::TriangleMesh& mesh) {
  // The mesh is watertight (edge-manifold, consistently oriented) iff no directed edge a→b
  // occurs twice and every a→b has its twin b→a: then each undirected edge is used by exactly
  // two triangles, once in each direction. The directed edges are grouped by their first vertex
  // (a counting sort: linear, where sorting all edges took most of the check), each vertex's
  // few targets sorted, and every twin looked up in its vertex's list.
  const int64_t n = int64_t(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c)
      if (t[c] < 0 || t[c] >= n) return false;
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) return false;
  }
  std::vector<uint32_t> first(static_cast<size_t>(n) + 1, 0);
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) ++first[static_cast<size_t>(t[c]) + 1];
  for (size_t v = 0; v < static_cast<size_t>(n); ++v) first[v + 1] += first[v];
  std::vector<uint32_t> target(3 * mesh.triangles.size());
  std::vector<uint32_t> fill(first.begin(), first.end() - 1);
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) target[fill[static_cast<size_t>(t[c])]++] = uint32_t(t[(c + 1) % 3]);
  for (size_t v = 0; v < static_cast<size_t>(n); ++v) {
    std::sort(target.begin() + first[v], target.begin() + first[v + 1]);
    if (std::adjacent_find(target.begin() + first[v], target.begin() + first[v + 1]) != target.begin() + first[v + 1])
      return false;
  }
  for (size_t a = 0; a < static_cast<size_t>(n); ++a)
    for (uint32_t e = first[a]; e < first[a + 1]; ++e) {
      const uint32_t b = target[e];
      if (!std::binary_search(target.begin() + first[b], target.begin() + first[b + 1], uint32_t(a))) return false;
    }
  return true;
}

double signedVolume(const core::TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return 0.0;
  // Sum of signed tetrahedra (reference point, triangle) — divergence theorem. Taking the
  // reference at a vertex rather than the world origin avoids cancellation for meshes far
  // from the origin; the sum is independent of the reference for a closed mesh.
  const Eigen::Vector3d ref = mesh.vertices[size_t(mesh.triangles[0][0])].cast<double>();
  double six_volume = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[size_t(t[0])].cast<double>() - ref;
    const Eigen::Vector3d b = mesh.vertices[size_t(t[1])].cast<double>() - ref;
    const Eigen::Vector3d c = mesh.vertices[size_t(t[2])].cast<double>() - ref;
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

double surfaceArea(const core::TriangleMesh& mesh) {
  double twice_area = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[size_t(t[0])].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[size_t(t[1])].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[size_t(t[2])].cast<double>();
    twice_area += (b - a).cross(c - a).norm();
  }
  return 0.5 * twice_area;
}

void paint(core::TriangleMesh& mesh, const std::array<uint8_t, 3>& rgb) {
  mesh.vertex_colors.assign(mesh.vertices.size(), rgb);
}

}  // namespace semfuse::mesh
