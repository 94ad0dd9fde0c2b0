#include "sim/internal/mesh_ground_truth.h"

#include "sim/internal/label_vote.h"
#include "sim/internal/mesh_parity.h"
#include "sim/renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace semfuse::sim::internal {

namespace {

/// Does the triangle overlap or touch the axis-aligned cube of half size h around c? The
/// separating axis test (Akenine-Möller 2001): box normals, the triangle normal and the nine
/// edge × axis cross products. Touching counts, with a tolerance of 1e-4 h, so that a quad
/// ending on a voxel face (a floor meeting a wall) reaches that voxel whatever the rounding.
bool triangleOverlapsCube(const Eigen::Vector3f& c, float h, const Eigen::Vector3f& a0,
                          const Eigen::Vector3f& a1, const Eigen::Vector3f& a2) {
  const Eigen::Vector3f v[3] = {a0 - c, a1 - c, a2 - c};
  const auto separated = [&](const Eigen::Vector3f& axis) {
    const float p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const float r = (1 + 1e-4f) * h * axis.cwiseAbs().sum();
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int a = 0; a < 3; ++a)
    if (separated(Eigen::Vector3f::Unit(a))) return false;
  const Eigen::Vector3f e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  const Eigen::Vector3f n = e[0].cross(e[1]);
  if (n.squaredNorm() > 0 && separated(n)) return false;
  for (const Eigen::Vector3f& edge : e) {
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3f axis = edge.cross(Eigen::Vector3f::Unit(a));
      if (axis.squaredNorm() > 0 && separated(axis)) return false;
    }
  }
  return true;
}

/// Exact squared Euclidean distance transform along one line (Felzenszwalb & Huttenlocher
/// 2012): f holds squared distances (∞ where unknown), replaced by the lower envelope.
void distanceTransform1d(std::vector<float>& f, std::vector<float>& d, std::vector<int>& v,
                         std::vector<float>& z) {
  const float inf = std::numeric_limits<float>::infinity();
  const int n = int(f.size());
  int k = -1;  // index of the rightmost parabola of the envelope
  for (int q = 0; q < n; ++q) {
    if (std::isinf(f[size_t(q)])) continue;  // no parabola at unknown samples
    float s = 0;
    while (k >= 0) {
      const int p = v[size_t(k)];
      s = ((f[size_t(q)] + float(q) * float(q)) - (f[size_t(p)] + float(p) * float(p))) / (2.f * float(q - p));
      if (s > z[size_t(k)]) break;
      --k;
    }
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -inf;
    } else {
      ++k;
      v[size_t(k)] = q;
      z[size_t(k)] = s;
    }
    z[size_t(k) + 1] = inf;
  }
  if (k < 0) return;  // no finite sample: all stay ∞
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[size_t(k) + 1] < float(q)) ++k;
    const int p = v[size_t(k)];
    d[size_t(q)] = float(q - p) * float(q - p) + f[size_t(p)];
  }
  f.swap(d);
}

/// Squared distance (in voxels) from each voxel to the nearest voxel with seed[v] != 0.
std::vector<float> squaredDistanceToSeeds(const core::Grid& grid, const std::vector<uint8_t>& seed) {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> dist(seed.size());
  for (size_t v = 0; v < seed.size(); ++v) dist[v] = seed[v] ? 0.f : inf;
  const int dims[3] = {grid.dims.x(), grid.dims.y(), grid.dims.z()};
  const int64_t stride[3] = {1, dims[0], int64_t(dims[0]) * dims[1]};
  for (int axis = 0; axis < 3; ++axis) {
    const int b = (axis + 1) % 3, c = (axis + 2) % 3;
    const int n = dims[axis];
#pragma omp parallel
    {
      std::vector<float> f(static_cast<size_t>(n)), d(static_cast<size_t>(n)), z(static_cast<size_t>(n) + 1);
      std::vector<int> v(static_cast<size_t>(n));
#pragma omp for schedule(static)
      for (int64_t line = 0; line < int64_t(dims[b]) * dims[c]; ++line) {
        const int64_t base = (line % dims[b]) * stride[b] + (line / dims[b]) * stride[c];
        for (int q = 0; q < n; ++q) f[size_t(q)] = dist[size_t(base + q * stride[axis])];
        distanceTransform1d(f, d, v, z);
        for (int q = 0; q < n; ++q) dist[size_t(base + q * stride[axis])] = f[size_t(q)];
      }
    }
  }
  return dist;
}

}  // namespace

core::LabelVolume meshGroundTruth(const Scene& scene, const core::Grid& grid, int supersample,
                                  double structure_depth_m) {
  const Renderer renderer(scene);
  const int n = supersample;
  const uint8_t free_label = uint8_t(scene.classes.size());
  const float vs = float(grid.voxel_size_m);
  const Eigen::Vector3f air_lo(scene.footprint[0][0], scene.footprint[0][1], scene.floor_z_m);
  const Eigen::Vector3f air_hi(scene.footprint[0][2], scene.footprint[0][3], scene.floor_z_m + scene.height_m);
  const Eigen::Vector3f grid_lo = grid.minCorner().cast<float>(), grid_hi = grid.maxCorner().cast<float>();
  const Eigen::Vector3i samples = n * grid.dims;
  const auto sampleCoord = [&](int axis, int s) { return grid_lo[axis] + vs * (float(s) + 0.5f) / float(n); };

  // 1. Parity rows: one ray per line of samples along each axis, from outside everything. The
  //    rows are offset by a small irrational fraction of the sample spacing so that geometry
  //    aligned with the grid (axis-aligned walls at round coordinates) is not hit at its edges.
  bool any_closed = false;
  for (const MeshObject& o : scene.objects) any_closed = any_closed || o.closed;
  std::array<std::vector<std::vector<InsideSpan>>, 3> rows;
  std::array<float, 3> row_start{};
  for (int a = 0; a < 3 && any_closed; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    row_start[a] = std::min(air_lo[a], grid_lo[a]) - vs;
    const float t_max = std::max(air_hi[a], grid_hi[a]) + vs - row_start[a];
    const float offset = vs / float(n) * 1.4142136e-3f;
    rows[size_t(a)].resize(size_t(samples[b]) * size_t(samples[c]));
#pragma omp parallel for schedule(dynamic, 64)
    for (int64_t r = 0; r < int64_t(rows[size_t(a)].size()); ++r) {
      Eigen::Vector3f origin;
      origin[a] = row_start[a];
      origin[b] = sampleCoord(b, int(r % samples[b])) + offset;
      origin[c] = sampleCoord(c, int(r / samples[b])) + 1.7320508f * offset;
      rows[size_t(a)][size_t(r)] = insideSpans(scene, renderer.castRayAll(origin, Eigen::Vector3f::Unit(a), t_max));
    }
  }
  const auto sampleLabel = [&](int sx, int sy, int sz) -> uint8_t {
    const int s[3] = {sx, sy, sz};
    int found[3] = {-1, -1, -1};
    if (any_closed) {
      for (int a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        const auto& spans = rows[size_t(a)][size_t(s[b]) + size_t(samples[b]) * size_t(s[c])];
        found[a] = spans.empty() ? -1 : objectAt(spans, sampleCoord(a, s[a]) - row_start[a]);
      }
    }
    const int o = voteOfThree(found[0], found[1], found[2]);
    if (o >= 0) return uint8_t(scene.objects[size_t(o)].label);
    const Eigen::Vector3f p(sampleCoord(0, sx), sampleCoord(1, sy), sampleCoord(2, sz));
    return scene.inAir(p) ? free_label : core::kUnknownLabel;
  };

  // 2. Voxels a triangle cuts may be mixed: they are supersampled. Open surfaces have no
  //    inside, so they label voxels themselves, as fusion would: the voxel whose centre lies
  //    within one voxel behind the surface (against its normal: the counter-clockwise side
  //    faces the camera), i.e. the one whose cube, moved half a voxel towards the front, the
  //    surface cuts (a hair less, 1e-3 voxel — beyond the touching tolerance — so that a
  //    plane on a voxel face or through voxel centres picks one voxel, not two).
  //    Of two open objects there, the first in scene order.
  const int64_t nv = grid.numVoxels();
  std::vector<uint8_t> cut(size_t(nv), 0);
  std::vector<uint32_t> open_object(size_t(nv), std::numeric_limits<uint32_t>::max());
  const float half = 0.5f * vs;
  for (size_t t = 0; t < scene.mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = scene.mesh.triangles[t];
    const Eigen::Vector3f& p0 = scene.mesh.vertices[size_t(tri[0])];
    const Eigen::Vector3f& p1 = scene.mesh.vertices[size_t(tri[1])];
    const Eigen::Vector3f& p2 = scene.mesh.vertices[size_t(tri[2])];
    const uint32_t object = scene.triangle_object[t];
    const bool open = !scene.objects[object].closed;
    const Eigen::Vector3f normal = (p1 - p0).cross(p2 - p0);
    if (!(normal.squaredNorm() > 0)) continue;  // degenerate: no area, no voxel
    const Eigen::Vector3f towards_front = (half - 1e-3f * vs) * normal.normalized();
    const Eigen::Vector3f lo = p0.cwiseMin(p1).cwiseMin(p2), hi = p0.cwiseMax(p1).cwiseMax(p2);
    const Eigen::Vector3i i0 =
        (grid.worldToVoxel(lo.cast<double>()).array() - 1).floor().cast<int>().max(0);
    const Eigen::Vector3i i1 =
        (grid.worldToVoxel(hi.cast<double>()).array() + 1).ceil().cast<int>().min(grid.dims.array() - 1);
    for (int k = i0.z(); k <= i1.z(); ++k)
      for (int j = i0.y(); j <= i1.y(); ++j)
        for (int i = i0.x(); i <= i1.x(); ++i) {
          const Eigen::Vector3f centre = grid.voxelCenter(i, j, k).cast<float>();
          const size_t v = size_t(grid.index(i, j, k));
          if (triangleOverlapsCube(centre, half, p0, p1, p2)) cut[v] = 1;
          if (open && triangleOverlapsCube(centre + towards_front, half, p0, p1, p2))
            open_object[v] = std::min(open_object[v], object);
        }
  }

  // 3. The vote per voxel.
  core::LabelVolume out(grid);
  std::vector<uint8_t> rescue(size_t(nv), core::kUnknownLabel);
  std::vector<uint16_t> rescue_count(size_t(nv), 0);
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t row = 0; row < int64_t(ny) * nz; ++row) {
    const int j = int(row % ny), k = int(row / ny);
    std::array<uint16_t, 256> counts;
    for (int i = 0; i < nx; ++i) {
      const size_t v = size_t(grid.index(i, j, k));
      const Eigen::Vector3f lo = grid.voxelCenter(i, j, k).cast<float>() - Eigen::Vector3f::Constant(half);
      const Eigen::Vector3f hi = lo + Eigen::Vector3f::Constant(vs);
      const bool straddles_air =
          ((lo.array() < air_lo.array()) && (hi.array() > air_lo.array())).any() ||
          ((lo.array() < air_hi.array()) && (hi.array() > air_hi.array())).any();
      uint8_t label;
      if (n == 1 || (!cut[v] && !straddles_air)) {
        label = sampleLabel(n * i + n / 2, n * j + n / 2, n * k + n / 2);
      } else {
        counts.fill(0);
        for (int c = 0; c < n; ++c)
          for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a) ++counts[sampleLabel(n * i + a, n * j + b, n * k + c)];
        const VoxelVote vote = voteSamples(counts, n * n * n, free_label);
        label = vote.label;
        rescue[v] = vote.rescue_class;
        rescue_count[v] = vote.rescue_count;
      }
      if (open_object[v] != std::numeric_limits<uint32_t>::max() && (label == free_label || label == core::kUnknownLabel))
        label = uint8_t(scene.objects[open_object[v]].label);
      out.labels[v] = label;
    }
  }
  rescueThinParts(grid, rescue, rescue_count, out.labels);

  // 4. Structure deeper than structure_depth_m inside is unobservable: unknown, as in
  //    generated rooms (there the distance is to the room's air, here to any voxel that is
  //    neither structure nor unknown).
  std::vector<uint8_t> is_structure(size_t(free_label), 0);
  bool any_structure = false;
  for (const MeshObject& o : scene.objects) {
    if (!o.structure) continue;
    is_structure[size_t(o.label)] = 1;
    any_structure = true;
  }
  if (any_structure) {
    std::vector<uint8_t> seed(static_cast<size_t>(nv));
    for (size_t v = 0; v < seed.size(); ++v) {
      const uint8_t l = out.labels[v];
      seed[v] = l != core::kUnknownLabel && (l >= free_label || !is_structure[l]);
    }
    const std::vector<float> d2 = squaredDistanceToSeeds(grid, seed);
    const float limit = float(structure_depth_m / grid.voxel_size_m);
    for (size_t v = 0; v < seed.size(); ++v) {
      const uint8_t l = out.labels[v];
      if (l < free_label && is_structure[l] && d2[v] > limit * limit) out.labels[v] = core::kUnknownLabel;
    }
  }
  return out;
}

}  // namespace semfuse::sim::internal
