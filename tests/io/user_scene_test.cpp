#include "io/user_scene.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/test_data.h"
#include "core/error.h"

namespace semfuse::io {
namespace {

const std::string kRoom = std::string(SEMFUSE_EXAMPLES_DIR) + "/user_room/room.obj";
const std::string kClasses = std::string(SEMFUSE_EXAMPLES_DIR) + "/user_room/classes.json";

std::string write(const test::TempDir& dir, const std::string& name, const std::string& text) {
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

/// Expects an IoError naming `path` whose message contains `needle`.
template <typename F>
void expectIoError(F&& f, const std::string& path, const std::string& needle) {
  try {
    f();
    FAIL() << "expected an error containing '" << needle << "'";
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(UserSceneTest, ReadsTheExampleRoomWithItsObjects) {
  const core::LabelledMesh m = readLabelledMesh(kRoom);
  const std::vector<std::string> names = {"floor", "ceiling", "wall_south", "wall_north", "wall_west", "wall_east",
                                          "table", "bed", "Cabinet.001", "chair_1", "vase"};
  EXPECT_EQ(m.object_names, names);
  // Quads become two triangles: 6 quads, 4 boxes of 6 quads, a tube of 16.
  EXPECT_EQ(m.mesh.triangles.size(), size_t(2 * (6 + 4 * 6 + 16)));
  ASSERT_EQ(m.triangle_object.size(), m.mesh.triangles.size());
  EXPECT_EQ(m.triangle_object.front(), 0u);
  EXPECT_EQ(m.triangle_object.back(), 10u);
  EXPECT_FLOAT_EQ(m.mesh.vertices[6 * 4].x(), 1.5f);  // the table's first corner
}

TEST(UserSceneTest, ObjFacesBeforeAnyNameBelongToTheFileStemAndRepeatedNamesMerge) {
  test::TempDir dir;
  const std::string path = write(dir, "desk.obj",
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\no leg\nf 1 2 4\no top\nf 2 3 4\n"
                                 "o leg\nf 1 3 4\n");
  const core::LabelledMesh m = readLabelledMesh(path);
  EXPECT_EQ(m.object_names, (std::vector<std::string>{"desk", "leg", "top"}));
  EXPECT_EQ(m.triangle_object, (std::vector<uint32_t>{0, 1, 2, 1}));
}

TEST(UserSceneTest, PlyObjectsComeFromFaceOrVertexIdProperties) {
  test::TempDir dir;
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                             "property float z\n";
  const std::string faces = write(dir, "faces.ply",
                                  header + "element face 2\nproperty list uchar int vertex_indices\n"
                                           "property int object_id\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                           "3 0 1 2 7\n3 0 1 3 12\n");
  const core::LabelledMesh f = readLabelledMesh(faces);
  EXPECT_EQ(f.object_names, (std::vector<std::string>{"7", "12"}));
  EXPECT_EQ(f.triangle_object, (std::vector<uint32_t>{0, 1}));
  const std::string vertices = write(dir, "vertices.ply",
                                     "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                     "property float z\nproperty ushort label\nelement face 2\n"
                                     "property list uchar int vertex_indices\nend_header\n0 0 0 4\n1 0 0 4\n0 1 0 9\n"
                                     "0 0 1 9\n3 0 1 2\n3 1 2 3\n");
  const core::LabelledMesh v = readLabelledMesh(vertices);  // two of three vertices decide
  EXPECT_EQ(v.object_names, (std::vector<std::string>{"4", "9"}));
  EXPECT_EQ(v.triangle_object, (std::vector<uint32_t>{0, 1}));
  const std::string plain = write(dir, "chair.ply",
                                  header + "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                           "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
  EXPECT_EQ(readLabelledMesh(plain).object_names, (std::vector<std::string>{"chair"}));
}

TEST(UserSceneTest, BadMeshFilesNameTheFile) {
  test::TempDir dir;
  expectIoError([&] { readLabelledMesh((dir / "none.obj").string()); }, (dir / "none.obj").string(), "no such file");
  const std::string stl = write(dir, "room.stl", "solid x\n");
  expectIoError([&] { readLabelledMesh(stl); }, stl, "unknown mesh format");
  const std::string empty = write(dir, "empty.obj", "v 0 0 0\n");
  expectIoError([&] { readLabelledMesh(empty); }, empty, "no faces");
  const std::string bad_index = write(dir, "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_THROW(readLabelledMesh(bad_index), core::IoError);
  const std::string nan = write(dir, "nan.obj", "v 0 0 1e400\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expectIoError([&] { readLabelledMesh(nan); }, nan, "not finite");
}

TEST(UserSceneTest, ClassMapsReadWithDefaultsAndRejectUnknownClasses) {
  const core::ClassMap example = readClassMap(kClasses);
  EXPECT_EQ(example.classes.size(), 11u);
  EXPECT_EQ(example.default_class, "objects");
  EXPECT_EQ(example.classify({"Cabinet.001", "vase", "wall_east"}), (std::vector<int>{9, 10, 2}));
  test::TempDir dir;
  const std::string minimal = write(dir, "min.json", R"({"rules": [{"pattern": "*", "class": "sofa"}]})");
  const core::ClassMap m = readClassMap(minimal);
  EXPECT_EQ(m.classes[0], "ceiling");  // SSCNet's 11 by default
  EXPECT_EQ(m.classify({"anything"}), std::vector<int>{6});
  const std::string typo = write(dir, "typo.json", R"({"rules": [{"pattern": "*", "class": "sofas"}]})");
  expectIoError([&] { readClassMap(typo); }, typo, "'sofas'");
  const std::string key = write(dir, "key.json", R"({"rule": []})");
  expectIoError([&] { readClassMap(key); }, key, "unknown key \"rule\"");
  const std::string garbled = write(dir, "garbled.json", "{\"rules\": [");
  expectIoError([&] { readClassMap(garbled); }, garbled, "invalid class map");
}

TEST(UserSceneTest, PoseListsTakeFourByFourOrThreeByFourRows) {
  test::TempDir dir;
  const std::string path = write(dir, "poses.txt",
                                 "# camera to world\n1 0 0 1  0 1 0 2  0 0 1 3  0 0 0 1\n\n"
                                 "0 -1 0 0.5  1 0 0 0  0 0 1 1.5\n");
  const std::vector<core::RigidTransform> poses = readPoseList(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(poses[1].rotation()(0, 1), -1);
  const std::string skewed = write(dir, "skewed.txt", "1 0 0 0  0 1 0 0  0 0 1 0\n2 0 0 0  0 1 0 0  0 0 1 0\n");
  expectIoError([&] { readPoseList(skewed); }, skewed, "line 2");
  const std::string short_line = write(dir, "short.txt", "1 0 0 0 0 1\n");
  expectIoError([&] { readPoseList(short_line); }, short_line, "expected 12 (3×4) or 16 (4×4) numbers");
  const std::string empty = write(dir, "empty.txt", "# nothing\n");
  expectIoError([&] { readPoseList(empty); }, empty, "no pose");
}

}  // namespace
}  // namespace semfuse::io
