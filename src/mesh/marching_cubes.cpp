#include "mesh/marching_cubes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "mesh/internal/case_table.h"

namespace semfuse::mesh {
namespace {

// Parallel layout (deterministic for any thread count): the cubes between voxel planes k and
// k+1 form slab k. Each slab emits its triangles in cube order, over the vertices it uses, each
// named by its global edge id (voxel index · 3 + axis, see internal/case_table.h). The vertices are
// the union of the edges the slabs use, in increasing edge id; an edge lies in one voxel plane p
// and is used only by slabs p−1 and p, so the union is a per-plane merge of two sorted lists.
// Nothing depends on which thread ran which slab, so the output is identical for any thread count.

constexpr int64_t kMinParallelVoxels = 32 * 32 * 32;

struct Slab {
  std::vector<int32_t> triangles;  ///< 3 per triangle: indices into `edges`
  std::vector<int64_t> edges;      ///< sorted unique global edge ids the slab's triangles use
  size_t split = 0;                ///< edges[0, split) lie in the slab's lower voxel plane
  std::vector<int32_t> global;     ///< final vertex index of each entry of `edges`
};

/// Per-thread scratch for meshSlab, allocated once per thread rather than per slab.
struct SlabScratch {
  std::vector<uint8_t> column, config;
  /// Local vertex of each edge the slab can touch (edge id − 3·plane·k: the x, y, z edges of
  /// voxel plane k, then the x, y edges of plane k + 1), or −1. Reset after every slab.
  std::vector<int32_t> slot;
  std::vector<std::pair<int64_t, int32_t>> order;  ///< (edge id, first-use index) for sorting
  std::vector<int32_t> rank;                       ///< first-use index -> sorted index
};

/// True when a cube with this case index crosses the surface (not all corners on one side).
inline bool crossing(uint8_t config) { return uint8_t(config + 1) > 1; }

/// Emits the triangles of slab k (the cubes with lowest corner in voxel plane k).
void meshSlab(const float* field, const uint8_t* valid, const Eigen::Vector3i& dims, float iso,
              int k, const std::array<int64_t, 12>& edge_offset, SlabScratch& scratch, Slab& slab) {
  const auto& table = internal::caseTable();
  const int nx = dims.x(), ny = dims.y();
  const int64_t plane = int64_t(nx) * ny;
  const int64_t slab_base = 3 * plane * k;
  for (int j = 0; j + 1 < ny; ++j) {
    const int64_t row = int64_t(nx) * (j + int64_t(ny) * k);
    const float* r00 = field + row;
    const float* r10 = r00 + nx;
    const float* r01 = r00 + plane;
    const float* r11 = r01 + nx;
    // Inside bits of the four voxels of column i, placed at the bits of the cube corners with
    // x offset 0 (corners 0, 2, 4, 6); the x+1 column supplies corners 1, 3, 5, 7 by a shift.
    // Branch-free so that the compiler vectorises it: this pass touches every voxel.
    uint8_t* col = scratch.column.data();
    for (int i = 0; i < nx; ++i) {
      col[i] = uint8_t(r00[i] < iso) | uint8_t(uint8_t(r10[i] < iso) << 2) |
               uint8_t(uint8_t(r01[i] < iso) << 4) | uint8_t(uint8_t(r11[i] < iso) << 6);
    }
    uint8_t* cfg = scratch.config.data();
    for (int i = 0; i + 1 < nx; ++i) cfg[i] = uint8_t(col[i] | (col[i + 1] << 1));
    if (valid) {  // a cube with any unobserved corner produces nothing
      const uint8_t* v00 = valid + row;
      const uint8_t* v10 = v00 + nx;
      const uint8_t* v01 = v00 + plane;
      const uint8_t* v11 = v01 + nx;
      for (int i = 0; i < nx; ++i) {
        col[i] = uint8_t((v00[i] != 0) & (v10[i] != 0) & (v01[i] != 0) & (v11[i] != 0));
      }
      for (int i = 0; i + 1 < nx; ++i) cfg[i] = (col[i] & col[i + 1]) ? cfg[i] : uint8_t(0);
    }
    const int num_cubes = nx - 1;
    int i = 0;
    while (i < num_cubes) {
      // Most cubes are far from the surface: skip 8 at a time when all are empty or all full.
      if (i + 8 <= num_cubes) {
        uint64_t word;
        std::memcpy(&word, cfg + i, 8);
        if (word == 0 || word == ~uint64_t(0)) {
          i += 8;
          continue;
        }
      }
      if (crossing(cfg[i])) {
        const internal::McCase& c = table[cfg[i]];
        // Edge ids relative to the slab's first edge index the dense scratch map directly: no
        // hashing, and each vertex is looked up once per cube instead of once per triangle.
        const int64_t cube_key = 3 * (row + i) - slab_base;
        int32_t local[12];
        for (uint32_t mask = c.edge_mask; mask != 0; mask &= mask - 1) {
          const int e = __builtin_ctz(mask);
          int32_t& slot = scratch.slot[size_t(cube_key + edge_offset[e])];
          if (slot < 0) {
            slot = int32_t(slab.edges.size());
            slab.edges.push_back(slab_base + cube_key + edge_offset[e]);
          }
          local[e] = slot;
        }
        for (int t = 0; t < 3 * c.num_triangles; ++t) slab.triangles.push_back(local[c.edges[t]]);
      }
      ++i;
    }
  }
  // Sort the slab's vertices by edge id (for the merge with the neighbouring slabs) and
  // renumber the triangles to match; reset the scratch map on the way.
  const size_t n = slab.edges.size();
  scratch.order.resize(n);
  for (size_t v = 0; v < n; ++v) {
    scratch.order[v] = {slab.edges[v], int32_t(v)};
    scratch.slot[size_t(slab.edges[v] - slab_base)] = -1;
  }
  std::sort(scratch.order.begin(), scratch.order.end());
  scratch.rank.resize(n);
  for (size_t v = 0; v < n; ++v) {
    slab.edges[v] = scratch.order[v].first;
    scratch.rank[size_t(scratch.order[v].second)] = int32_t(v);
  }
  for (int32_t& t : slab.triangles) t = scratch.rank[size_t(t)];
  const int64_t upper_plane_start = 3 * plane * (k + 1);
  slab.split = size_t(std::lower_bound(slab.edges.begin(), slab.edges.end(), upper_plane_start) -
                      slab.edges.begin());
  slab.global.assign(n, -1);
}

/// Merges the sorted edge lists `a` and `b` (duplicates between them allowed, none within) and
/// calls visit(edge, index in a or −1, index in b or −1) once per distinct edge, in order.
template <typename Visit>
void mergeUnique(const int64_t* a, size_t na, const int64_t* b, size_t nb, Visit&& visit) {
  size_t ia = 0, ib = 0;
  while (ia < na || ib < nb) {
    if (ib == nb || (ia < na && a[ia] < b[ib])) {
      visit(a[ia], int64_t(ia), int64_t(-1));
      ++ia;
    } else if (ia == na || b[ib] < a[ia]) {
      visit(b[ib], int64_t(-1), int64_t(ib));
      ++ib;
    } else {
      visit(a[ia], int64_t(ia), int64_t(ib));
      ++ia;
      ++ib;
    }
  }
}

}  // namespace

core::TriangleMesh marchingCubes(const std::vector<float>& field, const core::Grid& grid, float iso,
                                 const std::vector<uint8_t>* valid, std::vector<int64_t>* edge_ids) {
  grid.validate("marchingCubes");
  if (int64_t(field.size()) != grid.numVoxels()) {
    throw std::invalid_argument("marchingCubes: field has " + std::to_string(field.size()) +
                                " values but the grid has " + std::to_string(grid.numVoxels()) +
                                " voxels");
  }
  if (valid && int64_t(valid->size()) != grid.numVoxels()) {
    throw std::invalid_argument("marchingCubes: valid mask has " + std::to_string(valid->size()) +
                                " values but the grid has " + std::to_string(grid.numVoxels()) +
                                " voxels");
  }
  if (!std::isfinite(iso)) throw std::invalid_argument("marchingCubes: iso value is not finite");

  core::TriangleMesh mesh;
  if (edge_ids) edge_ids->clear();
  const Eigen::Vector3i dims = grid.dims;
  if (dims.minCoeff() < 2) return mesh;  // no cube has all 8 corners in the grid
  const int nx = dims.x(), ny = dims.y(), nz = dims.z();
  const int64_t plane = int64_t(nx) * ny;
  const int64_t stride[3] = {1, nx, plane};

  std::array<int64_t, 12> edge_offset{};  // global edge id of local edge e minus 3 · cube index
  for (int e = 0; e < 12; ++e) {
    const int c = internal::edgeStartCorner(e);
    edge_offset[e] =
        3 * ((c & 1) * stride[0] + ((c >> 1) & 1) * stride[1] + ((c >> 2) & 1) * stride[2]) +
        internal::edgeAxis(e);
  }

  const int num_slabs = nz - 1;
  // Small grids (tests, crops) are faster serially: every parallel region is a barrier, which
  // costs a scheduler time slice when the other cores are busy.
  const bool parallel = grid.numVoxels() >= kMinParallelVoxels;
  std::vector<Slab> slabs(num_slabs);
  const float* f = field.data();
  const uint8_t* v = valid ? valid->data() : nullptr;
#pragma omp parallel if (parallel)
  {
    SlabScratch scratch;
    scratch.column.resize(size_t(nx));
    scratch.config.resize(size_t(nx));
    scratch.slot.assign(size_t(6 * plane), -1);
#pragma omp for schedule(dynamic, 1)
    for (int k = 0; k < num_slabs; ++k) {
      meshSlab(f, v, dims, iso, k, edge_offset, scratch, slabs[k]);
    }
  }

  // Vertices of voxel plane p: the lower edges of slab p merged with the upper edges of slab
  // p − 1. First count (to place each plane's vertices), then fill.
  std::vector<int64_t> plane_offset(nz + 1, 0);
  const auto planeLists = [&](int p, const int64_t*& a, size_t& na, const int64_t*& b, size_t& nb) {
    a = b = nullptr;
    na = nb = 0;
    if (p < num_slabs) {
      a = slabs[p].edges.data();
      na = slabs[p].split;
    }
    if (p >= 1) {
      const Slab& below = slabs[p - 1];
      b = below.edges.data() + below.split;
      nb = below.edges.size() - below.split;
    }
  };
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int p = 0; p < nz; ++p) {
    const int64_t *a, *b;
    size_t na, nb;
    planeLists(p, a, na, b, nb);
    int64_t count = 0;
    mergeUnique(a, na, b, nb, [&](int64_t, int64_t, int64_t) { ++count; });
    plane_offset[p + 1] = count;
  }
  for (int p = 0; p < nz; ++p) plane_offset[p + 1] += plane_offset[p];
  const int64_t num_vertices = plane_offset[nz];
  if (num_vertices > std::numeric_limits<int32_t>::max()) {
    throw std::invalid_argument("marchingCubes: mesh has more than 2^31 vertices");
  }
  mesh.vertices.resize(size_t(num_vertices));
  if (edge_ids) edge_ids->resize(size_t(num_vertices));

  const double h = grid.voxel_size_m;
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int p = 0; p < nz; ++p) {
    const int64_t *a, *b;
    size_t na, nb;
    planeLists(p, a, na, b, nb);
    int64_t out = plane_offset[p];
    mergeUnique(a, na, b, nb, [&](int64_t edge, int64_t ia, int64_t ib) {
      if (ia >= 0) slabs[p].global[size_t(ia)] = int32_t(out);
      if (ib >= 0) slabs[p - 1].global[slabs[p - 1].split + size_t(ib)] = int32_t(out);
      const int64_t voxel = edge / 3;
      const int axis = int(edge % 3);
      const double f0 = f[voxel], f1 = f[voxel + stride[axis]];
      // Linear interpolation of the crossing (Lorensen & Cline 1987). f0 and f1 lie on opposite
      // sides of iso, so f1 − f0 ≠ 0; the guard only catches NaN/inf samples.
      double t = (double(iso) - f0) / (f1 - f0);
      if (!(t >= 0.0 && t <= 1.0)) t = 0.5;
      Eigen::Vector3d ijk(double(voxel % nx), double((voxel / nx) % ny), double(voxel / plane));
      ijk[axis] += t;
      mesh.vertices[size_t(out)] = (grid.origin_m + h * ijk).cast<float>();
      if (edge_ids) (*edge_ids)[size_t(out)] = edge;
      ++out;
    });
  }

  std::vector<int64_t> tri_offset(num_slabs + 1, 0);
  for (int k = 0; k < num_slabs; ++k) {
    tri_offset[k + 1] = tri_offset[k] + int64_t(slabs[k].triangles.size() / 3);
  }
  mesh.triangles.resize(size_t(tri_offset[num_slabs]));
#pragma omp parallel for schedule(dynamic, 4) if (parallel)
  for (int k = 0; k < num_slabs; ++k) {
    const Slab& s = slabs[k];
    Eigen::Vector3i* out = mesh.triangles.data() + tri_offset[k];
    for (size_t t = 0; t < s.triangles.size() / 3; ++t) {
      out[t] = Eigen::Vector3i(s.global[size_t(s.triangles[3 * t])],
                               s.global[size_t(s.triangles[3 * t + 1])],
                               s.global[size_t(s.triangles[3 * t + 2])]);
    }
  }
  return mesh;
}

namespace {

/// Marching cubes on −value (padded by one voxel of 0) at −0.5: inside is value > 0.5, and the
/// normals point towards decreasing value, i.e. out of the region. Negation is exact, so the
/// crossing is where the interpolated value itself is 0.5, just as if we meshed `value`.
/// Marching cubes at −0.5 on −value_of over the grid padded by one voxel of 0. `field` holds the
/// padded field: sized and zeroed on first use, only its interior rewritten when it is reused.
template <typename ValueOf>
core::TriangleMesh paddedSurface(const core::Grid& grid, ValueOf&& value_of, std::vector<float>& field) {
  core::Grid padded = grid;
  padded.dims = grid.dims + Eigen::Vector3i::Constant(2);
  padded.origin_m = grid.origin_m - Eigen::Vector3d::Constant(grid.voxel_size_m);
  if (field.size() != size_t(padded.numVoxels())) field.assign(size_t(padded.numVoxels()), 0.f);
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
#pragma omp parallel for schedule(static) if (grid.numVoxels() >= kMinParallelVoxels)
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      const int64_t src = grid.index(0, j, k);
      float* dst = field.data() + padded.index(1, j + 1, k + 1);
      for (int i = 0; i < nx; ++i) dst[i] = -value_of(src + i);
    }
  }
  return marchingCubes(field, padded, -0.5f);
}

}  // namespace

core::TriangleMesh labelSurface(const core::LabelVolume& labels, int label) {
  return std::move(labelSurfaces(labels, {label}).front());
}

std::vector<core::TriangleMesh> labelSurfaces(const core::LabelVolume& labels, const std::vector<int>& which) {
  labels.grid.validate("labelSurface");
  if (int64_t(labels.labels.size()) != labels.grid.numVoxels()) {
    throw std::invalid_argument("labelSurface: label volume has " +
                                std::to_string(labels.labels.size()) + " labels but its grid has " +
                                std::to_string(labels.grid.numVoxels()) + " voxels");
  }
  for (int label : which)
    if (label < 0 || label > 255)
      throw std::invalid_argument("labelSurface: label " + std::to_string(label) + " is outside [0, 255]");
  std::vector<core::TriangleMesh> out;
  std::vector<float> field;
  const uint8_t* data = labels.labels.data();
  for (int label : which) {
    const uint8_t l = uint8_t(label);
    if (std::find(labels.labels.begin(), labels.labels.end(), l) == labels.labels.end())
      out.emplace_back();
    else
      out.push_back(paddedSurface(labels.grid, [data, l](int64_t n) { return data[n] == l ? 1.f : 0.f; }, field));
  }
  return out;
}

core::TriangleMesh probabilitySurface(const std::vector<float>& probability,
                                      const core::Grid& grid) {
  grid.validate("probabilitySurface");
  if (int64_t(probability.size()) != grid.numVoxels()) {
    throw std::invalid_argument("probabilitySurface: " + std::to_string(probability.size()) +
                                " probabilities but the grid has " +
                                std::to_string(grid.numVoxels()) + " voxels");
  }
  const float* data = probability.data();
  std::vector<float> field;
  return paddedSurface(grid, [data](int64_t n) { return data[n]; }, field);
}

}  // namespace semfuse::mesh
