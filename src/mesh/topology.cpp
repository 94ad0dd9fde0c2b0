#include "mesh/topology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

namespace semfuse::mesh {

bool isWatertight(const core::TriangleMesh& mesh) {
  // Directed edges a→b as 64-bit keys. The mesh is watertight (edge-manifold, consistently
  // oriented) iff no directed edge occurs twice and every a→b has its twin b→a: then each
  // undirected edge is used by exactly two triangles, once in each direction.
  const int64_t n = int64_t(mesh.vertices.size());
  std::vector<uint64_t> edges;
  edges.reserve(3 * mesh.triangles.size());
  const auto key = [](uint32_t a, uint32_t b) { return (uint64_t(a) << 32) | b; };
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) {
      if (t[c] < 0 || t[c] >= n) return false;
    }
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) return false;
    for (int c = 0; c < 3; ++c) edges.push_back(key(uint32_t(t[c]), uint32_t(t[(c + 1) % 3])));
  }
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
  // Every twin present, with no duplicate edges: the reversed edges, sorted, are the edges
  // (a second sort, sequential, rather than a binary search per edge).
  std::vector<uint64_t> twins(edges.size());
  std::transform(edges.begin(), edges.end(), twins.begin(),
                 [&](uint64_t e) { return key(uint32_t(e), uint32_t(e >> 32)); });
  std::sort(twins.begin(), twins.end());
  return twins == edges;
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
