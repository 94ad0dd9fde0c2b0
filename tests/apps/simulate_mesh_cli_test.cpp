// End-to-end tests of `semfuse simulate --mesh`: a user's OBJ with a class map becomes a dataset
// whose ground truth agrees with what a perfect sensor fuses; poses and up axes are honoured;
// bad files fail cleanly, naming the file, before anything is written.
#include "common/test_data.h"
#include "io/dataset_reader.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace semfuse {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

const std::string kRoom = std::string(SEMFUSE_EXAMPLES_DIR) + "/user_room/room.obj";
const std::string kClasses = std::string(SEMFUSE_EXAMPLES_DIR) + "/user_room/classes.json";

test::CommandResult cli(const std::string& args) { return test::runCommand(test::cliPath() + " " + args); }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

int countLabel(const core::Dataset& ds, uint8_t label) {
  const auto& l = ds.ground_truth->labels;
  return int(std::count(l.begin(), l.end(), label));
}

TEST(SimulateMeshCli, AUsersRoomBecomesADatasetThatAPerfectSensorFusesIntoItsGroundTruth) {
  TempDir tmp;
  const std::string sim = (tmp / "sim").string();
  auto r = cli("simulate -q --mesh " + kRoom + " --labels " + kClasses +
               " --frames 60 --sensors perfect,kinect --voxel-size 0.05 --preview --out " + sim);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path scene = tmp / "sim" / "room";
  for (const char* f : {"dataset.json", "ground_truth.npz", "scene.ply", "preview/layout.png", "preview/kinect.png"})
    EXPECT_TRUE(fs::exists(scene / f)) << f;
  const nlohmann::json splits = readJson(tmp / "sim" / "splits.json");
  EXPECT_EQ(splits["test"], nlohmann::json::array({"room"}));
  const nlohmann::json summary = readJson(tmp / "sim" / "simulation.json");
  const nlohmann::json& objects = summary["scenes"][0]["objects"];
  ASSERT_EQ(objects.size(), 11u);
  EXPECT_EQ(objects[8]["name"], "Cabinet.001");
  EXPECT_EQ(objects[8]["class"], "furniture");
  EXPECT_EQ(objects[8]["closed"], true);
  EXPECT_EQ(objects[10]["class"], "objects");  // the vase, by the default
  EXPECT_EQ(objects[10]["closed"], false);

  const core::Dataset ds = io::openDataset(scene.string());
  ASSERT_EQ(ds.sensors.size(), 2u);
  EXPECT_EQ(ds.sensors[0].size(), 60u);
  // The table [1.5, 2.5] × [1.2, 2.0] × [0, 0.7] at 5 cm: 20 × 16 × 14 voxels.
  EXPECT_EQ(countLabel(ds, 7), 20 * 16 * 14);

  r = cli("fuse -q --dataset " + scene.string() + " --sensors perfect --voxel-size 0.05 --out " +
          (tmp / "fused").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = cli("eval --pred " + (tmp / "fused").string() + " --gt " + scene.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json m = readJson(tmp / "fused" / "metrics.json");
  // The surfaces lie on voxel faces (round coordinates, a voxel of margin): fusion's occupied
  // voxel (centre behind the surface) and the ground truth's agree almost everywhere.
  EXPECT_GT(m["observed_occupied"].get<int64_t>(), 5000);
  EXPECT_GE(m["sa_observed"].get<double>(), 0.97) << r.output;
}

TEST(SimulateMeshCli, PosesAndTheUpAxisAreHonoured) {
  TempDir tmp;
  // Two views from the room's middle, as 4×4 and 3×4 rows: looking along +x and along +y.
  const std::string poses = (tmp / "poses.txt").string();
  std::ofstream(poses) << "# camera to world, z up\n0 0 1 2  -1 0 0 1.7  0 -1 0 1.4  0 0 0 1\n"
                          "1 0 0 2  0 0 1 1.7  0 -1 0 1.4\n";
  auto r = cli("simulate -q --mesh " + kRoom + " --labels " + kClasses + " --poses " + poses +
               " --sensors perfect --voxel-size 0.1 --out " + (tmp / "z").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const core::Dataset z = io::openDataset((tmp / "z" / "room").string());
  ASSERT_EQ(z.sensors[0].size(), 2u);
  EXPECT_NEAR(z.sensors[0].pose(1).translation().y(), 1.7, 1e-9);

  // The same room and views written y-up, (x, y, z) -> (x, z, −y): the same dataset.
  std::ifstream in(kRoom);
  std::ofstream out(tmp / "room.obj");
  std::string line;
  while (std::getline(in, line)) {
    double x, y, zc;
    if (std::sscanf(line.c_str(), "v %lf %lf %lf", &x, &y, &zc) == 3) {
      out << "v " << x << " " << zc << " " << -y << "\n";
    } else {
      out << line << "\n";
    }
  }
  out.close();
  const std::string poses_y = (tmp / "poses_y.txt").string();
  std::ofstream(poses_y) << "0 0 1 2  0 -1 0 1.4  1 0 0 -1.7\n1 0 0 2  0 -1 0 1.4  0 0 -1 -1.7\n";
  r = cli("simulate -q --mesh " + (tmp / "room.obj").string() + " --labels " + kClasses + " --poses " + poses_y +
          " --up y --sensors perfect --voxel-size 0.1 --out " + (tmp / "y").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const core::Dataset y = io::openDataset((tmp / "y" / "room").string());
  EXPECT_TRUE(y.ground_truth->grid == z.ground_truth->grid);
  EXPECT_EQ(y.ground_truth->labels, z.ground_truth->labels);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_LT((y.sensors[0].pose(i).matrix() - z.sensors[0].pose(i).matrix()).cwiseAbs().maxCoeff(), 1e-6);
    const core::Frame fz = z.sensors[0].load(i), fy = y.sensors[0].load(i);
    double max_diff = 0;
    for (int v = 0; v < fz.depth_m.height(); ++v)
      for (int u = 0; u < fz.depth_m.width(); ++u)
        max_diff = std::max(max_diff, double(std::abs(fz.depth_m(u, v) - fy.depth_m(u, v))));
    EXPECT_LT(max_diff, 1e-3) << "frame " << i;
  }
}

TEST(SimulateMeshCli, BadFilesAndOptionsFailNamingTheProblemAndWriteNothing) {
  TempDir tmp;
  const std::string out = (tmp / "out").string();
  auto r = cli("simulate -q --mesh " + kRoom + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--mesh and --labels go together"), std::string::npos) << r.output;
  const std::string bad_poses = (tmp / "bad_poses.txt").string();
  std::ofstream(bad_poses) << "1 0 0 0  0 1 0 0  0 0 1 0\n1 0 0 0  0 2 0 0  0 0 1 0\n";
  r = cli("simulate -q --mesh " + kRoom + " --labels " + kClasses + " --poses " + bad_poses + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(bad_poses + ": line 2"), std::string::npos) << r.output;
  r = cli("simulate -q --mesh " + kRoom + " --labels " + kClasses + " --poses " + bad_poses + " --frames 5 --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--frames and --poses exclude each other"), std::string::npos) << r.output;
  const std::string strict = (tmp / "strict.json").string();
  std::ofstream(strict) << R"({"rules": [{"pattern": "wall*", "class": "wall"}]})";
  r = cli("simulate -q --mesh " + kRoom + " --labels " + strict + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find(kRoom), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no rule matches 7 object(s): 'floor', 'ceiling', 'table'"), std::string::npos) << r.output;
  r = cli("simulate -q --scenes 2 --mesh " + kRoom + " --labels " + kClasses + " --out " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--mesh simulates one scene"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace semfuse
