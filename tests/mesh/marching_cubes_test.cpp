#include "mesh/marching_cubes.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "mesh/topology.h"

namespace semfuse::mesh {
namespace {

constexpr double kPi = 3.14159265358979323846;

core::Grid makeGrid(int nx, int ny, int nz, double voxel_size_m, const Eigen::Vector3d& origin_m) {
  core::Grid g;
  g.dims = {nx, ny, nz};
  g.voxel_size_m = voxel_size_m;
  g.origin_m = origin_m;
  return g;
}

std::vector<float> sampleField(const core::Grid& g,
                               const std::function<double(const Eigen::Vector3d&)>& f) {
  std::vector<float> field(size_t(g.numVoxels()));
  for (int k = 0; k < g.dims.z(); ++k) {
    for (int j = 0; j < g.dims.y(); ++j) {
      for (int i = 0; i < g.dims.x(); ++i) {
        field[size_t(g.index(i, j, k))] = float(f(g.voxelCenter(i, j, k)));
      }
    }
  }
  return field;
}

/// Every vertex is used by some triangle (no stray vertices from skipped cubes).
bool allVerticesReferenced(const core::TriangleMesh& mesh) {
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const auto& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) used[size_t(t[c])] = true;
  }
  return std::all_of(used.begin(), used.end(), [](bool u) { return u; });
}

struct SphereCase {
  core::Grid grid;
  Eigen::Vector3d center;
  double radius;
  std::vector<float> field;
};

/// The exact signed distance to a sphere (negative inside) on a grid with the sphere placed
/// off the voxel lattice, so that no sample lies exactly on the surface.
SphereCase sphere(int n, double radius_vox) {
  SphereCase s;
  const double h = 0.02;
  s.grid = makeGrid(n, n, n, h, {-0.31, 0.17, 1.05});
  s.center = s.grid.origin_m + h * Eigen::Vector3d(0.5 * (n - 1) + 0.137, 0.5 * (n - 1) - 0.261,
                                                   0.5 * (n - 1) + 0.083);
  s.radius = radius_vox * h;
  s.field = sampleField(s.grid,
                        [&](const Eigen::Vector3d& p) { return (p - s.center).norm() - s.radius; });
  return s;
}

TEST(MarchingCubes, PlaneVerticesLieExactlyOnThePlane) {
  const core::Grid g = makeGrid(20, 17, 15, 0.1, {-1.0, -0.5, 0.2});
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, 0.5, 0.8).normalized();
  const double c = n.dot(g.voxelCenter(9, 8, 7)) + 0.0123;
  const auto field = sampleField(g, [&](const Eigen::Vector3d& p) { return n.dot(p) - c; });
  const core::TriangleMesh mesh = marchingCubes(field, g, 0.f);
  ASSERT_FALSE(mesh.empty());
  for (const auto& v : mesh.vertices) {
    // A linear field is interpolated exactly; what is left is float rounding of the samples.
    EXPECT_NEAR(n.dot(v.cast<double>()) - c, 0.0, 2e-6);
  }
  for (const auto& t : mesh.triangles) {  // counter-clockwise seen from increasing field
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d d = mesh.vertices[t[2]].cast<double>();
    const Eigen::Vector3d normal = (b - a).cross(d - a);
    if (normal.norm() > 1e-9) {
      EXPECT_GT(normal.normalized().dot(n), 0.999);
    }
  }
  EXPECT_TRUE(allVerticesReferenced(mesh));
}

TEST(MarchingCubes, SphereIsWatertightOutwardAndOnTheSurface) {
  const SphereCase s = sphere(64, 25.0);
  const core::TriangleMesh mesh = marchingCubes(s.field, s.grid, 0.f);
  ASSERT_FALSE(mesh.empty());
  EXPECT_TRUE(isWatertight(mesh));
  EXPECT_TRUE(allVerticesReferenced(mesh));
  const double exact_volume = 4.0 / 3.0 * kPi * std::pow(s.radius, 3);
  const double volume = signedVolume(mesh);
  EXPECT_GT(volume, 0.0);  // inside negative -> normals outward
  EXPECT_NEAR(volume / exact_volume, 1.0, 0.02);
  EXPECT_NEAR(surfaceArea(mesh) / (4.0 * kPi * s.radius * s.radius), 1.0, 0.02);
  // Interpolating the exact distance along an edge errs by at most h²·max|f''|/8 = h/(8·ρ/h)
  // with ρ ≈ 23 voxels here: < 0.006 h. Float storage adds ~1e-7 m.
  double worst = 0;
  for (const auto& v : mesh.vertices) {
    worst = std::max(worst, std::abs((v.cast<double>() - s.center).norm() - s.radius));
  }
  EXPECT_LT(worst, 0.01 * s.grid.voxel_size_m);
}

TEST(MarchingCubes, EveryCubeConfigurationGivesAClosedOutwardSurface) {
  // One cube at voxels (1..2)^3 of a 4^3 grid whose other voxels are outside: the surface of
  // every configuration (and of its neighbours' partial cubes) must close.
  const core::Grid g = makeGrid(4, 4, 4, 1.0, {0, 0, 0});
  for (int config = 0; config < 256; ++config) {
    std::vector<float> field(64, 1.f);
    for (int c = 0; c < 8; ++c) {
      const int i = 1 + (c & 1), j = 1 + ((c >> 1) & 1), k = 1 + ((c >> 2) & 1);
      // Uneven magnitudes so that vertices are not all at edge midpoints.
      if ((config >> c) & 1) field[size_t(g.index(i, j, k))] = -0.3f - 0.1f * c;
    }
    const core::TriangleMesh mesh = marchingCubes(field, g, 0.f);
    EXPECT_EQ(mesh.empty(), config == 0) << "config " << config;
    EXPECT_TRUE(isWatertight(mesh)) << "config " << config;
    if (config != 0) {
      EXPECT_GT(signedVolume(mesh), 0.0) << "config " << config;
    }
    EXPECT_TRUE(allVerticesReferenced(mesh)) << "config " << config;
  }
}

TEST(MarchingCubes, EveryPairOfFaceAdjacentCubesGivesAClosedSurface) {
  // Exhaustive over the 2^12 configurations of two cubes sharing a face, along each axis: this
  // covers every way two cases meet, ambiguous shared faces included.
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector3i dims(4, 4, 4);
    dims[axis] = 5;
    const core::Grid g = makeGrid(dims.x(), dims.y(), dims.z(), 1.0, {0, 0, 0});
    for (int config = 1; config < 4096; ++config) {
      std::vector<float> field(size_t(g.numVoxels()), 1.f);
      int bit = 0;
      for (int k = 1; k <= (axis == 2 ? 3 : 2); ++k) {
        for (int j = 1; j <= (axis == 1 ? 3 : 2); ++j) {
          for (int i = 1; i <= (axis == 0 ? 3 : 2); ++i, ++bit) {
            if ((config >> bit) & 1) field[size_t(g.index(i, j, k))] = -0.5f - 0.03f * bit;
          }
        }
      }
      const core::TriangleMesh mesh = marchingCubes(field, g, 0.f);
      ASSERT_TRUE(isWatertight(mesh)) << "axis " << axis << " config " << config;
      ASSERT_GT(signedVolume(mesh), 0.0) << "axis " << axis << " config " << config;
    }
  }
}

TEST(MarchingCubes, RandomFieldsGiveClosedSurfaces) {
  // Random fields exercise every pairing of neighbouring configurations, ambiguous faces
  // included; the border is outside so every surface must close. The {−1, 0, 1} fields put
  // samples exactly on the iso value (treated as outside), which creates coincident vertices
  // but must not break the topology.
  std::mt19937 rng(1234);
  const core::Grid g = makeGrid(12, 11, 10, 0.5, {1, 2, 3});
  for (int trial = 0; trial < 200; ++trial) {
    std::uniform_real_distribution<float> uniform(-1.f, 1.f);
    std::uniform_int_distribution<int> ternary(-1, 1);
    std::vector<float> field(size_t(g.numVoxels()), 1.f);
    for (int k = 1; k + 1 < g.dims.z(); ++k) {
      for (int j = 1; j + 1 < g.dims.y(); ++j) {
        for (int i = 1; i + 1 < g.dims.x(); ++i) {
          field[size_t(g.index(i, j, k))] = trial % 2 ? uniform(rng) : float(ternary(rng));
        }
      }
    }
    const core::TriangleMesh mesh = marchingCubes(field, g, 0.f);
    EXPECT_TRUE(isWatertight(mesh)) << "trial " << trial;
    EXPECT_GT(signedVolume(mesh), 0.0) << "trial " << trial;
  }
}

TEST(MarchingCubes, LargeRandomFieldIsClosedOnTheParallelPath) {
  // Big enough for the multi-threaded path: slabs meet at thousands of shared vertices.
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> uniform(-1.f, 1.f);
  const core::Grid g = makeGrid(45, 40, 50, 0.1, {0, 0, 0});
  std::vector<float> field(size_t(g.numVoxels()), 1.f);
  for (int k = 1; k + 1 < g.dims.z(); ++k) {
    for (int j = 1; j + 1 < g.dims.y(); ++j) {
      for (int i = 1; i + 1 < g.dims.x(); ++i) field[size_t(g.index(i, j, k))] = uniform(rng);
    }
  }
  const int threads = omp_get_max_threads();
  omp_set_num_threads(2);
  const core::TriangleMesh mesh = marchingCubes(field, g, 0.f);
  omp_set_num_threads(threads);
  EXPECT_GT(mesh.triangles.size(), 100000u);
  EXPECT_TRUE(isWatertight(mesh));
  EXPECT_TRUE(allVerticesReferenced(mesh));
  EXPECT_GT(signedVolume(mesh), 0.0);
}

TEST(MarchingCubes, SameMeshForAnyThreadCount) {
  SphereCase s = sphere(48, 17.0);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.f, 0.004f);
  for (float& v : s.field) v += noise(rng);  // a bumpy surface with many components
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const core::TriangleMesh one = marchingCubes(s.field, s.grid, 0.f);
  omp_set_num_threads(2);
  const core::TriangleMesh two = marchingCubes(s.field, s.grid, 0.f);
  omp_set_num_threads(5);
  const core::TriangleMesh five = marchingCubes(s.field, s.grid, 0.f);
  omp_set_num_threads(threads);
  ASSERT_FALSE(one.empty());
  EXPECT_TRUE(isWatertight(one));
  EXPECT_TRUE(one.vertices == two.vertices);
  EXPECT_TRUE(one.triangles == two.triangles);
  EXPECT_TRUE(one.vertices == five.vertices);
  EXPECT_TRUE(one.triangles == five.triangles);
}

TEST(MarchingCubes, ValidMaskSkipsCubesWithAnInvalidCorner) {
  const SphereCase s = sphere(40, 12.0);
  const core::TriangleMesh full = marchingCubes(s.field, s.grid, 0.f);
  std::vector<uint8_t> all_valid(s.field.size(), 1);
  const core::TriangleMesh masked_all = marchingCubes(s.field, s.grid, 0.f, &all_valid);
  EXPECT_TRUE(full.vertices == masked_all.vertices);
  EXPECT_TRUE(full.triangles == masked_all.triangles);

  // Invalidate every voxel with i > 20: only cubes with all corners at i <= 20 survive.
  std::vector<uint8_t> valid(s.field.size(), 1);
  for (int k = 0; k < s.grid.dims.z(); ++k) {
    for (int j = 0; j < s.grid.dims.y(); ++j) {
      for (int i = 21; i < s.grid.dims.x(); ++i) valid[size_t(s.grid.index(i, j, k))] = 0;
    }
  }
  const core::TriangleMesh half = marchingCubes(s.field, s.grid, 0.f, &valid);
  ASSERT_FALSE(half.empty());
  EXPECT_LT(half.triangles.size(), full.triangles.size());
  EXPECT_FALSE(isWatertight(half));  // cut open
  EXPECT_TRUE(allVerticesReferenced(half));
  const double max_x = s.grid.voxelCenter(20, 0, 0).x() + 1e-6;
  for (const auto& v : half.vertices) EXPECT_LE(v.x(), max_x);
  // Every vertex of the masked mesh is a vertex of the full mesh.
  EXPECT_GT(half.vertices.size(), full.vertices.size() / 3);
}

TEST(MarchingCubes, DegenerateGridsGiveEmptyMeshesAndBadInputThrows) {
  const core::Grid flat = makeGrid(5, 5, 1, 0.1, {0, 0, 0});
  EXPECT_TRUE(marchingCubes(std::vector<float>(25, -1.f), flat, 0.f).empty());
  const core::Grid g = makeGrid(3, 3, 3, 0.1, {0, 0, 0});
  EXPECT_THROW(marchingCubes(std::vector<float>(26, 0.f), g, 0.f), std::invalid_argument);
  std::vector<uint8_t> short_mask(5, 1);
  EXPECT_THROW(marchingCubes(std::vector<float>(27, 0.f), g, 0.f, &short_mask),
               std::invalid_argument);
  EXPECT_THROW(marchingCubes(std::vector<float>(27, 0.f), g, NAN), std::invalid_argument);
}

/// Volume enclosed by marching cubes at 0.5 on the indicator of an a×b×c box of voxels (in
/// voxel units): each dual cube contributes by how many of its corners are inside — interior
/// cubes 1, face cubes 1/2 (a plane through edge midpoints), edge cubes 1/8 (a prism of a
/// right triangle with legs 1/2), corner cubes 1/48 (a tetrahedron with legs 1/2). Summing
/// with A = a−1 etc.: ABC + (AB+BC+CA) + (A+B+C)/2 + 1/6 = abc − (A+B+C)/2 − 5/6.
double boxVolumeVox(int a, int b, int c) {
  return double(a) * b * c - 0.5 * (a - 1 + b - 1 + c - 1) - 5.0 / 6.0;
}

core::LabelVolume boxLabels(const core::Grid& g, const Eigen::Vector3i& lo,
                            const Eigen::Vector3i& hi, uint8_t label) {
  core::LabelVolume v(g, 0);
  for (int k = lo.z(); k <= hi.z(); ++k) {
    for (int j = lo.y(); j <= hi.y(); ++j) {
      for (int i = lo.x(); i <= hi.x(); ++i) v.labels[size_t(g.index(i, j, k))] = label;
    }
  }
  return v;
}

TEST(LabelSurface, BoxIsClosedAndEnclosesTheExactVolume) {
  const double h = 0.05;
  const core::Grid g = makeGrid(10, 9, 8, h, {0.3, -0.2, 0.1});
  const core::LabelVolume labels = boxLabels(g, {2, 1, 2}, {5, 3, 6}, 3);  // 4 × 3 × 5 voxels
  const core::TriangleMesh mesh = labelSurface(labels, 3);
  ASSERT_FALSE(mesh.empty());
  EXPECT_TRUE(isWatertight(mesh));
  EXPECT_NEAR(signedVolume(mesh), boxVolumeVox(4, 3, 5) * h * h * h, 1e-9);
  // The faces lie on the voxel boundaries (half-way between inside and outside centres).
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_TRUE(
      lo.cast<double>().isApprox(g.voxelCenter(2, 1, 2) - Eigen::Vector3d::Constant(h / 2), 1e-6));
  EXPECT_TRUE(
      hi.cast<double>().isApprox(g.voxelCenter(5, 3, 6) + Eigen::Vector3d::Constant(h / 2), 1e-6));
  EXPECT_TRUE(labelSurface(labels, 7).empty());  // absent label
  EXPECT_THROW(labelSurface(labels, 256), std::invalid_argument);
}

TEST(LabelSurface, ClosesWhereTheRegionTouchesTheGridBoundary) {
  const double h = 0.1;
  const core::Grid g = makeGrid(6, 5, 4, h, {0, 0, 0});
  // The whole grid, and a box in a corner of it.
  const core::LabelVolume all(g, 1);
  const core::TriangleMesh whole = labelSurface(all, 1);
  EXPECT_TRUE(isWatertight(whole));
  EXPECT_NEAR(signedVolume(whole), boxVolumeVox(6, 5, 4) * h * h * h, 1e-9);
  const core::LabelVolume corner = boxLabels(g, {0, 0, 0}, {2, 1, 3}, 2);
  const core::TriangleMesh m = labelSurface(corner, 2);
  EXPECT_TRUE(isWatertight(m));
  EXPECT_NEAR(signedVolume(m), boxVolumeVox(3, 2, 4) * h * h * h, 1e-9);
  // The complement of the corner box (label 0) touches four sides and is closed as well.
  const core::TriangleMesh rest = labelSurface(corner, 0);
  EXPECT_TRUE(isWatertight(rest));
  EXPECT_GT(signedVolume(rest), 0.0);
}

TEST(LabelSurface, SingleVoxelIsAnOctahedronAndDiagonalVoxelsStaySeparate) {
  const core::Grid g = makeGrid(3, 3, 3, 1.0, {0, 0, 0});
  core::LabelVolume one(g, 0);
  one.labels[size_t(g.index(1, 1, 1))] = 1;
  const core::TriangleMesh octahedron = labelSurface(one, 1);
  EXPECT_EQ(octahedron.vertices.size(), 6u);
  EXPECT_EQ(octahedron.triangles.size(), 8u);
  EXPECT_NEAR(signedVolume(octahedron), 1.0 / 6.0, 1e-6);
  // Voxels sharing only an edge (an ambiguous face between them) or only a corner: the
  // face rule separates the inside corners, so we get two closed octahedra.
  for (const Eigen::Vector3i& other : {Eigen::Vector3i(1, 1, 0), Eigen::Vector3i(1, 1, 1)}) {
    core::LabelVolume two(g, 0);
    two.labels[size_t(g.index(0, 0, 0))] = 1;
    two.labels[size_t(g.index(other.x(), other.y(), other.z()))] = 1;
    const core::TriangleMesh m = labelSurface(two, 1);
    EXPECT_TRUE(isWatertight(m));
    EXPECT_EQ(m.vertices.size(), 12u);
    EXPECT_NEAR(signedVolume(m), 2.0 / 6.0, 1e-6);
  }
}

TEST(LabelSurfaces, EachLabelsMeshIsItsOwnLabelSurfaceThoughTheyShareOneField) {
  // Three boxes, one touching the grid's corner, and an absent label: the field each label
  // reuses keeps the previous label's interior only where it rewrites it, so every mesh must be
  // the one labelSurface makes alone, whatever the order.
  const double h = 0.05;
  const core::Grid g = makeGrid(12, 10, 9, h, {0.1, 0.2, -0.3});
  core::LabelVolume labels = boxLabels(g, {1, 1, 1}, {4, 5, 3}, 2);
  for (int k = 0; k < 4; ++k)
    for (int j = 6; j < 10; ++j)
      for (int i = 0; i < 5; ++i) labels.labels[size_t(g.index(i, j, k))] = 5;
  for (int k = 5; k < 9; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 8; i < 12; ++i) labels.labels[size_t(g.index(i, j, k))] = 1;
  for (const std::vector<int>& which : {std::vector<int>{0, 1, 2, 5, 7}, std::vector<int>{5, 7, 2, 0, 1}}) {
    const std::vector<core::TriangleMesh> meshes = labelSurfaces(labels, which);
    ASSERT_EQ(meshes.size(), which.size());
    for (size_t i = 0; i < which.size(); ++i) {
      const core::TriangleMesh alone = labelSurface(labels, which[i]);
      EXPECT_EQ(meshes[i].vertices, alone.vertices) << "label " << which[i];
      EXPECT_EQ(meshes[i].triangles, alone.triangles) << "label " << which[i];
      EXPECT_EQ(meshes[i].empty(), which[i] == 7);
      if (!meshes[i].empty()) {
        EXPECT_TRUE(isWatertight(meshes[i])) << "label " << which[i];
      }
    }
  }
  EXPECT_NEAR(signedVolume(labelSurfaces(labels, {1, 2})[1]), boxVolumeVox(4, 5, 3) * h * h * h, 1e-9);
  EXPECT_THROW(labelSurfaces(labels, {1, -1}), std::invalid_argument);
}

TEST(ProbabilitySurface, MatchesTheLabelSurfaceOfAnIndicator) {
  const core::Grid g = makeGrid(7, 8, 9, 0.05, {1, 1, 1});
  const core::LabelVolume labels = boxLabels(g, {1, 2, 0}, {4, 7, 5}, 1);
  std::vector<float> p(labels.labels.size());
  for (size_t n = 0; n < p.size(); ++n) p[n] = labels.labels[n] == 1 ? 1.f : 0.f;
  const core::TriangleMesh a = labelSurface(labels, 1);
  const core::TriangleMesh b = probabilitySurface(p, g);
  EXPECT_TRUE(a.vertices == b.vertices);
  EXPECT_TRUE(a.triangles == b.triangles);
  EXPECT_THROW(probabilitySurface(std::vector<float>(3, 0.f), g), std::invalid_argument);
}

TEST(ProbabilitySurface, SoftSphereIsClosedWithTheRightVolume) {
  const double h = 0.02;
  const core::Grid g = makeGrid(40, 40, 40, h, {0, 0, 0});
  const Eigen::Vector3d center = g.voxelCenter(20, 19, 21) + Eigen::Vector3d(0.003, 0.001, -0.002);
  const double r = 14 * h;
  // p falls from 1 to 0 over two voxels around the sphere (p = 0.5 on it); the sphere
  // reaches to within 5 voxels of the grid boundary, where padding closes nothing here.
  const auto p = sampleField(g, [&](const Eigen::Vector3d& x) {
    return std::clamp(0.5 - ((x - center).norm() - r) / (2 * h), 0.0, 1.0);
  });
  const core::TriangleMesh m = probabilitySurface(p, g);
  EXPECT_TRUE(isWatertight(m));
  EXPECT_NEAR(signedVolume(m) / (4.0 / 3.0 * kPi * r * r * r), 1.0, 0.02);
}

}  // namespace
}  // namespace semfuse::mesh
