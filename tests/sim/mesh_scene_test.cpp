#include "sim/mesh_scene.h"

#include "core/palette.h"
#include "sim/ground_truth.h"
#include "sim/renderer.h"
#include "sim/simulated_dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace semfuse::sim {
namespace {

constexpr int kCeiling = 0, kFloor = 1, kWall = 2, kTable = 7, kObjects = 10;
constexpr uint8_t kFree = 11, kUnknown = core::kUnknownLabel;

/// Builds a labelled mesh object by object.
class MeshBuilder {
 public:
  void quad(const std::string& name, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
            const Eigen::Vector3f& d) {
    const uint32_t o = object(name);
    const int base = int(m_.mesh.vertices.size());
    for (const auto& p : {a, b, c, d}) m_.mesh.vertices.push_back(p);
    triangle(o, base, base + 1, base + 2);
    triangle(o, base, base + 2, base + 3);
  }
  /// A closed axis-aligned box (12 triangles, shared corners).
  void box(const std::string& name, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
    const uint32_t o = object(name);
    const int base = int(m_.mesh.vertices.size());
    for (int i = 0; i < 8; ++i)
      m_.mesh.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
    static const int kQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : kQuads) {
      triangle(o, base + q[0], base + q[1], base + q[2]);
      triangle(o, base + q[0], base + q[2], base + q[3]);
    }
  }
  /// An open tube (no caps) around the z axis through (x, y).
  void tube(const std::string& name, float x, float y, float r, float z0, float z1) {
    const uint32_t o = object(name);
    const int base = int(m_.mesh.vertices.size()), n = 12;
    for (int i = 0; i < n; ++i) {
      const float a = 6.2831853f * float(i) / n;
      m_.mesh.vertices.emplace_back(x + r * std::cos(a), y + r * std::sin(a), z0);
      m_.mesh.vertices.emplace_back(x + r * std::cos(a), y + r * std::sin(a), z1);
    }
    for (int i = 0; i < n; ++i) {
      const int b0 = base + 2 * i, b1 = base + 2 * ((i + 1) % n);
      triangle(o, b0, b1, b1 + 1);
      triangle(o, b0, b1 + 1, b0 + 1);
    }
  }
  const core::LabelledMesh& mesh() const { return m_; }

 private:
  uint32_t object(const std::string& name) {
    m_.object_names.push_back(name);
    return uint32_t(m_.object_names.size() - 1);
  }
  void triangle(uint32_t o, int a, int b, int c) {
    m_.mesh.triangles.emplace_back(a, b, c);
    m_.triangle_object.push_back(o);
  }
  core::LabelledMesh m_;
};

core::ClassMap sscnetMap() {
  core::ClassMap map;
  map.classes = core::sscnetClasses();
  map.rules = {{"floor*", "floor"}, {"ceiling", "ceiling"}, {"wall*", "wall"}, {"table*", "table"}};
  map.default_class = "objects";
  return map;
}

/// A 4 × 3.5 × 2.6 m room of open quads facing inwards with a closed table and an open tube
/// (normals outwards). At 0.1 m voxels the grid's faces lie on multiples of 0.1 m, and so do
/// the table's, 1/6 voxel from the nearest samples (centres ± 1/3 voxel).
core::LabelledMesh room() {
  const float X = 4.0f, Y = 3.5f, Z = 2.6f;
  MeshBuilder b;
  b.quad("floor", {0, 0, 0}, {X, 0, 0}, {X, Y, 0}, {0, Y, 0});
  b.quad("ceiling", {0, 0, Z}, {0, Y, Z}, {X, Y, Z}, {X, 0, Z});
  b.quad("wall_south", {0, 0, 0}, {0, 0, Z}, {X, 0, Z}, {X, 0, 0});
  b.quad("wall_north", {0, Y, 0}, {X, Y, 0}, {X, Y, Z}, {0, Y, Z});
  b.quad("wall_west", {0, 0, 0}, {0, Y, 0}, {0, Y, Z}, {0, 0, Z});
  b.quad("wall_east", {X, 0, 0}, {X, 0, Z}, {X, Y, Z}, {X, Y, 0});
  b.box("Table", {1.5f, 1.2f, 0.0f}, {2.5f, 2.0f, 0.7f});
  b.tube("vase", 3.0f, 2.5f, 0.08f, 0.011f, 0.28f);
  return b.mesh();
}

/// The ground-truth grid simulate uses for mesh scenes: a voxel of margin.
core::Grid gridOf(const Scene& s, double voxel) {
  const Eigen::Vector3d m = Eigen::Vector3d::Constant(voxel);
  return core::Grid::fromBounds(s.boundsMin().cast<double>() - m, s.boundsMax().cast<double>() + m, voxel);
}

uint8_t at(const core::LabelVolume& v, int i, int j, int k) { return v.labels[size_t(v.grid.index(i, j, k))]; }

int count(const core::LabelVolume& v, uint8_t label) {
  return int(std::count(v.labels.begin(), v.labels.end(), label));
}

TEST(MeshSceneTest, ObjectsGetClassesClosednessAndTheBoundingBoxAsAir) {
  const Scene s = sceneFromMesh(room(), sscnetMap(), 3);
  ASSERT_EQ(s.objects.size(), 8u);
  EXPECT_EQ(s.objects[0].label, kFloor);
  EXPECT_EQ(s.objects[1].label, kCeiling);
  EXPECT_EQ(s.objects[2].label, kWall);
  EXPECT_EQ(s.objects[6].label, kTable);  // "Table" matches "table*" case-insensitively
  EXPECT_EQ(s.objects[7].label, kObjects);  // the default
  for (int o = 0; o < 6; ++o) {
    EXPECT_FALSE(s.objects[size_t(o)].closed) << s.objects[size_t(o)].name;
    EXPECT_TRUE(s.objects[size_t(o)].structure) << s.objects[size_t(o)].name;
  }
  EXPECT_TRUE(s.objects[6].closed);
  EXPECT_FALSE(s.objects[6].structure);
  EXPECT_FALSE(s.objects[7].closed);  // a tube without caps
  EXPECT_NEAR(s.objects[6].centroid.x(), 2.0f, 1e-5f);
  EXPECT_NEAR(s.objects[6].centroid.z(), 0.35f, 1e-5f);
  EXPECT_EQ(s.materials.size(), 8u);
  EXPECT_FLOAT_EQ(s.floor_z_m, 0.f);
  EXPECT_FLOAT_EQ(s.height_m, 2.6f);
  EXPECT_TRUE(s.inAir({2.0f, 1.0f, 1.5f}));
  EXPECT_FALSE(s.inAir({4.1f, 1.0f, 1.5f}));
}

TEST(MeshSceneTest, ClosednessSurvivesTriangleSoupsWithRepeatedVertices) {
  // The same box with three vertices of its own per triangle: welded by position.
  MeshBuilder b;
  b.box("box", {0, 0, 0}, {1, 1, 1});
  core::LabelledMesh soup;
  soup.object_names = b.mesh().object_names;
  for (const Eigen::Vector3i& t : b.mesh().mesh.triangles) {
    const int base = int(soup.mesh.vertices.size());
    for (int c = 0; c < 3; ++c) soup.mesh.vertices.push_back(b.mesh().mesh.vertices[size_t(t[c])]);
    soup.mesh.triangles.emplace_back(base, base + 1, base + 2);
    soup.triangle_object.push_back(0);
  }
  EXPECT_TRUE(sceneFromMesh(soup, sscnetMap(), 0).objects[0].closed);
  soup.mesh.triangles.pop_back();  // a hole
  soup.triangle_object.pop_back();
  EXPECT_FALSE(sceneFromMesh(soup, sscnetMap(), 0).objects[0].closed);
}

TEST(MeshSceneTest, UnmatchedNamesWithoutDefaultAreAnErrorListingThem) {
  core::ClassMap map = sscnetMap();
  map.default_class.clear();
  try {
    sceneFromMesh(room(), map, 0);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'vase'"), std::string::npos) << e.what();
  }
  map.rules.push_back({"vase", "sofa"});
  EXPECT_EQ(sceneFromMesh(room(), map, 0).objects[7].label, 6);
  map.rules.push_back({"x", "piano"});
  EXPECT_THROW(sceneFromMesh(room(), map, 0), std::invalid_argument);
}

TEST(MeshSceneTest, EnclosingObjectIsTheClosedObjectAroundAPoint) {
  const Scene s = sceneFromMesh(room(), sscnetMap(), 0);
  const Renderer r(s);
  EXPECT_EQ(enclosingObject(s, r, {2.0f, 1.6f, 0.4f}), 6);
  EXPECT_EQ(enclosingObject(s, r, {1.49f, 1.6f, 0.4f}), -1);
  EXPECT_EQ(enclosingObject(s, r, {2.0f, 1.0f, 1.5f}), -1);
  EXPECT_EQ(enclosingObject(s, r, {3.0f, 2.5f, 0.2f}), -1);  // inside the open tube
}

TEST(MeshSceneTest, GroundTruthFillsClosedObjectsAndPutsOpenSurfacesInTheLayerBehindThem) {
  const Scene s = sceneFromMesh(room(), sscnetMap(), 0);
  const core::Grid grid = gridOf(s, 0.1);
  ASSERT_EQ(grid.dims, Eigen::Vector3i(42, 37, 28));  // centres at 0.05 + 0.1 k, from −0.05
  const core::LabelVolume gt = sceneGroundTruth(s, grid);
  // Table: x centres 1.55..2.45 (10), y 1.25..1.95 (8), z 0.05..0.65 (7).
  EXPECT_EQ(count(gt, kTable), 10 * 8 * 7);
  // The floor, ceiling and walls face the room: each labels the margin layer behind it.
  for (int j = 1; j < 36; ++j)
    for (int i = 1; i < 41; ++i) {
      EXPECT_EQ(at(gt, i, j, 0), kFloor) << i << "," << j;
      const bool table = i >= 16 && i <= 25 && j >= 13 && j <= 20;
      const bool tube = (i == 30 || i == 31) && (j == 25 || j == 26);
      EXPECT_EQ(at(gt, i, j, 1), table ? kTable : tube ? kObjects : kFree) << i << "," << j;
      EXPECT_EQ(at(gt, i, j, 27), kCeiling) << i << "," << j;
    }
  for (int k = 1; k < 27; ++k) {
    EXPECT_EQ(at(gt, 0, 10, k), kWall);
    EXPECT_EQ(at(gt, 41, 10, k), kWall);
    EXPECT_EQ(at(gt, 10, 0, k), kWall);
    EXPECT_EQ(at(gt, 10, 36, k), kWall);
    EXPECT_EQ(at(gt, 10, 10, k), kFree);
  }
  // The tube (r 8 cm around (3.0, 2.5), outward normals) labels the four voxels inside its
  // wall in the three layers it spans.
  EXPECT_EQ(count(gt, kObjects), 4 * 3);
  EXPECT_EQ(at(gt, 31, 26, 3), kObjects);
  EXPECT_EQ(at(gt, 31, 26, 4), kFree);
  // The margin shell is structure but for its 8 corners: √3 voxels = 0.17 m from the nearest
  // free voxel, deeper than the 0.15 m that structure is kept to.
  EXPECT_EQ(count(gt, kUnknown), 8);
  EXPECT_EQ(count(gt, kWall), (2 * (42 + 37) - 4) * 26);
}

TEST(MeshSceneTest, GroundTruthKeepsStructureOnlyNearTheAirAndRescuesThinParts) {
  MeshBuilder b;
  // The bounding box [0, 2]² × [−0.5, 1]: voxel centres at 0.05 + 0.1 k.
  b.box("floor_slab", {0.0f, 0.0f, -0.5f}, {2.0f, 2.0f, 0.02f});
  b.quad("ceiling", {0, 0, 1}, {0, 2, 1}, {2, 2, 1}, {2, 0, 1});
  b.box("table_top", {0.5f, 0.5f, 0.71f}, {1.5f, 1.5f, 0.74f});  // 3 cm at 10 cm voxels
  const Scene s = sceneFromMesh(b.mesh(), sscnetMap(), 0);
  const core::Grid grid = gridOf(s, 0.1);
  // The slab's 20 × 20 columns: its top layer (centre −0.05) borders the air; the next is
  // 0.2 m deep, beyond 0.15 m. (The 2 cm above −0.0 are a fifth of a voxel: free.)
  const core::LabelVolume shallow = sceneGroundTruth(s, grid, 3, 0.15);
  EXPECT_EQ(count(shallow, kFloor), 20 * 20);
  const core::LabelVolume deep = sceneGroundTruth(s, grid, 3, 0.25);
  EXPECT_EQ(count(deep, kFloor), 2 * 20 * 20);
  // The table top fills a third of the layer at z = 0.75 (samples 0.717, 0.75, 0.783) over
  // x, y = 0.55..1.45: rescued, one layer.
  EXPECT_EQ(count(shallow, kTable), 10 * 10);
}

TEST(MeshSceneTest, GroundTruthIsRotationInvariantForQuarterTurns) {
  // The room turned by 90° about z, (x, y) -> (3.5 − y, x): the labels turn with it, voxel for
  // voxel (the centres map onto each other).
  core::LabelledMesh turned = room();
  for (Eigen::Vector3f& v : turned.mesh.vertices) v = Eigen::Vector3f(3.5f - v.y(), v.x(), v.z());
  const Scene a = sceneFromMesh(room(), sscnetMap(), 0), b = sceneFromMesh(turned, sscnetMap(), 0);
  const core::LabelVolume ga = sceneGroundTruth(a, gridOf(a, 0.1)), gb = sceneGroundTruth(b, gridOf(b, 0.1));
  ASSERT_EQ(gb.grid.dims, Eigen::Vector3i(37, 42, 28));
  int differ = 0;
  for (int k = 0; k < 28; ++k)
    for (int j = 0; j < 37; ++j)
      for (int i = 0; i < 42; ++i) differ += at(ga, i, j, k) != at(gb, 36 - j, i, k);
  // Only where two open surfaces meet may the first-in-file rule pick differently (none here).
  EXPECT_EQ(differ, 0);
}

TEST(MeshSceneTest, UserScenesSimulateAlongTheirPosesOrAGeneratedLoop) {
  SimulationOptions options;
  options.sensors = {"perfect"};
  options.frames = 12;
  options.voxel_size_m = 0.1;
  const auto specs = sensorSpecs(options);
  auto scene = std::make_shared<const Scene>(sceneFromMesh(room(), sscnetMap(), 0));
  const SimulatedScene generated = simulateUserScene(options, specs, scene, "room", {});
  ASSERT_EQ(generated.trajectory.size(), 12u);
  const Renderer renderer(*scene);
  for (const core::RigidTransform& T : generated.trajectory) {
    const Eigen::Vector3f p = T.translation().cast<float>();
    EXPECT_TRUE(scene->inAir(p));
    EXPECT_EQ(enclosingObject(*scene, renderer, p), -1);
    EXPECT_GE(p.z(), 1.2f);
    EXPECT_LE(p.z(), 1.8f);
  }
  const std::vector<core::RigidTransform> poses = {
      core::RigidTransform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 1, 1.5))};
  const SimulatedScene given = simulateUserScene(options, specs, scene, "room", poses);
  ASSERT_EQ(given.dataset.sensors.size(), 1u);
  ASSERT_EQ(given.dataset.sensors[0].size(), 1u);
  EXPECT_TRUE(given.dataset.ground_truth->grid == gridOf(*scene, 0.1));
  EXPECT_EQ(count(*given.dataset.ground_truth, kTable), 10 * 8 * 7);
}

}  // namespace
}  // namespace semfuse::sim
