// End-to-end tests of `semfuse fuse`: the built-in room, the real 7-Scenes frames, and every
// kind of bad input (clear message naming the file, non-zero exit, no output left behind).
#include "common/synthetic.h"
#include "common/test_data.h"
#include "core/palette.h"
#include "eval/point_index.h"
#include "io/dataset_reader.h"
#include "io/image_io.h"
#include "io/npz.h"
#include "io/ply.h"
#include "mesh/topology.h"
#include "sim/box_scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace semfuse {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

test::CommandResult fuse(const std::string& args) {
  return test::runCommand(test::cliPath() + " fuse -q " + args);
}

/// Nothing but what the test created may remain next to a failed output.
void expectNoOutput(const TempDir& dir, const std::string& out_name) {
  EXPECT_FALSE(fs::exists(dir / out_name)) << out_name << " must not be created on failure";
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos)
        << "leftover staging directory " << e.path();
}

TEST(FuseCli, BuiltinRoomRecoversObservedLabelsAndWritesWatertightClassMeshes) {
  TempDir tmp;
  const auto r = fuse("--out " + (tmp / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = readJson(tmp / "out" / "summary.json");
  EXPECT_EQ(summary["num_labels"], 12);
  EXPECT_EQ(summary["sensors"][0]["frames"], 60);
  EXPECT_TRUE(summary.contains("seed"));
  for (const auto& m : summary["meshes"]) {
    EXPECT_GT(m["triangles"].get<int>(), 0) << m["file"];
    if (m["label"] != "tsdf") {
      EXPECT_TRUE(m["watertight"].get<bool>()) << m["file"];
    }
  }

  const auto npz = io::readNpz((tmp / "out" / "volumes.npz").string());
  const auto labels = npz.at("labels").as<uint8_t>();
  const auto dims = npz.at("dims").as<int32_t>();
  const auto origin = npz.at("origin").as<double>();
  core::Grid grid;
  grid.origin_m = {origin[0], origin[1], origin[2]};
  grid.voxel_size_m = npz.at("voxel_size").as<double>()[0];
  grid.dims = {dims[0], dims[1], dims[2]};
  ASSERT_EQ(labels.size(), static_cast<size_t>(grid.numVoxels()));
  const core::LabelVolume gt = sim::groundTruth(sim::demoRoom(), grid);

  // Perfect depth and labels: observed ground-truth-occupied voxels that the fusion labels as
  // occupied must carry the right class; most observed occupied voxels are labelled occupied.
  const auto counts = npz.at("sensor_perfect_count").as<uint32_t>();
  const auto data_term = npz.at("data_term").as<float>();
  const int K = 12, free_label = 11;
  int64_t occupied_observed = 0, correct = 0;
  for (size_t v = 0; v < labels.size(); ++v) {
    if (gt.labels[v] == core::kUnknownLabel || gt.labels[v] == free_label) continue;
    // Observed = inside the band of at least one frame (a non-zero class cost).
    bool in_band = false;
    for (int l = 0; l < K - 1; ++l) in_band |= data_term[v * K + l] != 0;
    if (counts[v] == 0 || !in_band) continue;
    ++occupied_observed;
    correct += labels[v] == gt.labels[v];
  }
  ASSERT_GT(occupied_observed, 5000);
  EXPECT_GE(static_cast<double>(correct) / occupied_observed, 0.95)
      << correct << " of " << occupied_observed;
}

TEST(FuseCli, SevenScenesMeshLiesOnTheMeasuredDepth) {
  SEMFUSE_REQUIRE_DATA("7scenes-50");
  TempDir tmp;
  const std::string data = test::sharedData("7scenes-50").string();
  const auto r = fuse("--dataset " + data + " --voxel-size 0.02 --out " + (tmp / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const core::TriangleMesh mesh = io::readPly((tmp / "out" / "mesh_tsdf.ply").string());
  // The frames see a few square metres of surface: at 2 cm that is tens of thousands of
  // triangles (about 50k).
  ASSERT_GT(mesh.triangles.size(), 20000u);

  const core::Dataset ds = io::openDataset(data);
  const core::SensorStream& s = ds.sensors.at(0);
  std::vector<Eigen::Vector3f> points;
  for (size_t i = 0; i < s.size(); ++i) {
    const core::Frame f = s.load(i);
    for (int v = 0; v < f.depth_m.height(); v += 2)
      for (int u = 0; u < f.depth_m.width(); u += 2) {
        const float d = f.depth_m(u, v);
        if (d > 0)
          points.push_back((f.T_world_camera * s.info().intrinsics.unproject(u, v, d)).cast<float>());
      }
  }
  const eval::PointIndex index(std::move(points));
  const double med = eval::median(index.nearestDistances(mesh.vertices));
  EXPECT_LT(med, 0.02) << "median vertex-to-depth distance " << med << " m";
  std::printf("median mesh-vertex to depth-point distance: %.4f m over %zu vertices\n", med,
              mesh.vertices.size());
  const nlohmann::json summary = readJson(tmp / "out" / "summary.json");
  EXPECT_EQ(summary["sensors"][0]["frames"], 50);
  EXPECT_EQ(summary["num_labels"], 2);
}

// ---- bad input ---------------------------------------------------------------------------

/// A minimal valid 7-Scenes layout: 3 frames of a wall at 1.5 m.
fs::path writeSevenScenes(const TempDir& tmp, const std::string& name = "scene") {
  const fs::path dir = tmp / name;
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "frame-%06d", i);
    io::writeDepthPng((dir / (std::string(stem) + ".depth.png")).string(),
                      core::DepthImage(64, 48, 1, 1.5f), 1000);
    io::writePng((dir / (std::string(stem) + ".color.png")).string(), core::ColorImage(64, 48, 3, 128));
    std::ofstream pose(dir / (std::string(stem) + ".pose.txt"));
    pose << "1 0 0 " << 0.01 * i << "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  }
  std::ofstream k(dir / "camera-intrinsics.txt");
  k << "50 0 31.5\n0 50 23.5\n0 0 1\n";
  return dir;
}

TEST(FuseCli, ValidFixtureFuses) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  const auto r = fuse("--dataset " + dir.string() + " --voxel-size 0.05 --out " + (tmp / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(tmp / "out" / "volumes.npz"));
  // fuse lets idle OpenMP workers sleep (its decoding threads need the cores), unless the user
  // chose a wait policy.
  EXPECT_EQ(readJson(tmp / "out" / "summary.json").at("openmp_wait_policy"), "PASSIVE");
  const auto active = test::runCommand("OMP_WAIT_POLICY=ACTIVE " + test::cliPath() + " fuse -q --dataset " +
                                       dir.string() + " --voxel-size 0.05 --out " + (tmp / "active").string());
  ASSERT_EQ(active.exit_code, 0) << active.output;
  EXPECT_EQ(readJson(tmp / "active" / "summary.json").at("openmp_wait_policy"), "ACTIVE");
}

struct BadCase {
  std::string what;
  std::string expected_in_message;
};

void expectFailure(const TempDir& tmp, const std::string& args, const std::vector<std::string>& needles) {
  const auto r = fuse(args + " --out " + (tmp / "out").string());
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  for (const auto& n : needles) EXPECT_NE(r.output.find(n), std::string::npos) << "missing '" << n << "' in: " << r.output;
  EXPECT_LT(std::count(r.output.begin(), r.output.end(), '\n'), 3) << "one clear line: " << r.output;
  expectNoOutput(tmp, "out");
}

TEST(FuseCliBadInput, MissingDataset) {
  TempDir tmp;
  expectFailure(tmp, "--dataset " + (tmp / "nope").string(), {(tmp / "nope").string()});
}

TEST(FuseCliBadInput, UnreadableDepthFile) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  std::ofstream(dir / "frame-000001.depth.png") << "this is not a png";
  expectFailure(tmp, "--dataset " + dir.string(), {"frame-000001.depth.png"});
}

TEST(FuseCliBadInput, MissingPoseFile) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  fs::remove(dir / "frame-000002.pose.txt");
  expectFailure(tmp, "--dataset " + dir.string(), {"frame-000002.pose.txt"});
}

TEST(FuseCliBadInput, EightBitDepth) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  io::writePng((dir / "frame-000001.depth.png").string(), core::GrayImage(64, 48, 1, 100));
  expectFailure(tmp, "--dataset " + dir.string(), {"frame-000001.depth.png", "16-bit"});
}

TEST(FuseCliBadInput, WrongImageSize) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  io::writeDepthPng((dir / "frame-000002.depth.png").string(), core::DepthImage(32, 24, 1, 1.5f), 1000);
  expectFailure(tmp, "--dataset " + dir.string(), {"frame-000002.depth.png", "32x24"});
}

TEST(FuseCliBadInput, NonRigidPose) {
  TempDir tmp;
  const fs::path dir = writeSevenScenes(tmp);
  std::ofstream(dir / "frame-000001.pose.txt") << "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  expectFailure(tmp, "--dataset " + dir.string(), {"frame-000001.pose.txt", "rigid"});
}

TEST(FuseCliBadInput, VolumeTooLargeForMemory) {
  TempDir tmp;
  expectFailure(tmp, "--voxel-size 0.0004", {"memory", "voxel size"});
}

TEST(FuseCliBadInput, UnknownSensor) {
  TempDir tmp;
  expectFailure(tmp, "--sensors lidar", {"lidar", "perfect"});
}

TEST(FuseCliBadInput, MalformedBounds) {
  TempDir tmp;
  expectFailure(tmp, "--bounds 0,0,0,1,1", {"--bounds"});
}

TEST(FuseCliBadInput, ExistingOutputIsKeptWithoutForce) {
  TempDir tmp;
  fs::create_directories(tmp / "out");
  std::ofstream(tmp / "out" / "keep.txt") << "precious";
  const auto r = fuse("--out " + (tmp / "out").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("already exists"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(tmp / "out" / "keep.txt"));
  const auto forced = fuse("--force --out " + (tmp / "out").string());
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_FALSE(fs::exists(tmp / "out" / "keep.txt"));
  EXPECT_TRUE(fs::exists(tmp / "out" / "summary.json"));
}

TEST(FuseCli, HelpListsExamples) {
  const auto r = test::runCommand(test::cliPath() + " fuse --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("Examples:"), std::string::npos);
  EXPECT_NE(r.output.find("--voxel-size"), std::string::npos);
}

/// A native dataset with float32 depth whose second frame holds `bad` at one pixel.
fs::path writeFloatDepthNative(const TempDir& tmp, float bad) {
  const fs::path dir = tmp / "native";
  fs::create_directories(dir / "cam" / "depth");
  std::ofstream(dir / "dataset.json") << R"({"format": "semfuse-native", "version": 1,
    "name": "float-depth", "classes": ["occupied"],
    "sensors": [{"name": "cam", "model": "perfect", "width": 64, "height": 48, "fx": 50, "fy": 50,
                 "cx": 31.5, "cy": 23.5, "frame_rate_hz": 30, "depth_scale": 1000,
                 "depth_format": "float32", "folder": "cam"}]})";
  std::ofstream traj(dir / "cam" / "trajectory.txt");
  for (int i = 0; i < 2; ++i) {
    traj << i / 30.0 << " 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
    core::DepthImage d(64, 48, 1, 1.5f);
    if (i == 1) d(10, 20) = bad;
    char name[32];
    std::snprintf(name, sizeof name, "%06d.tiff", i);
    io::writeDepthFloat((dir / "cam" / "depth" / name).string(), d);
  }
  return dir;
}

TEST(FuseCli, FloatDepthNativeDatasetFuses) {
  TempDir tmp;
  const fs::path dir = writeFloatDepthNative(tmp, 2.0f);
  const auto r = fuse("--dataset " + dir.string() + " --out " + (tmp / "out").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(FuseCliBadInput, NaNDepth) {
  TempDir tmp;
  const fs::path dir = writeFloatDepthNative(tmp, std::numeric_limits<float>::quiet_NaN());
  expectFailure(tmp, "--dataset " + dir.string(), {"000001.tiff", "NaN", "(10, 20)"});
}

TEST(FuseCliBadInput, InfiniteDepth) {
  TempDir tmp;
  const fs::path dir = writeFloatDepthNative(tmp, std::numeric_limits<float>::infinity());
  expectFailure(tmp, "--dataset " + dir.string(), {"000001.tiff", "infinite"});
}

TEST(FuseCliBadInput, NegativeDepth) {
  TempDir tmp;
  const fs::path dir = writeFloatDepthNative(tmp, -0.5f);
  expectFailure(tmp, "--dataset " + dir.string(), {"000001.tiff", "negative"});
}


}  // namespace
}  // namespace semfuse

namespace semfuse {
namespace {

TEST(RenderCli, RendersAFuseResultAndRejectsBadAxis) {
  TempDir tmp;
  ASSERT_EQ(fuse("--out " + (tmp / "out").string()).exit_code, 0);
  const std::string png = (tmp / "room.png").string();
  auto r = test::runCommand(test::cliPath() + " render --input " + (tmp / "out").string() +
                            " --width 200 --height 150 --out " + png);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const core::ColorImage img = io::readColorImage(png);
  EXPECT_EQ(img.width(), 200);
  int coloured = 0;
  for (size_t i = 0; i < img.size(); i += 3) coloured += img.data()[i] != 255 || img.data()[i + 1] != 255;
  EXPECT_GT(coloured, 200 * 150 / 10);
  r = test::runCommand(test::cliPath() + " render --input " + (tmp / "out").string() +
                       " --up w --out " + (tmp / "bad.png").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--up"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "bad.png"));
  r = test::runCommand(test::cliPath() + " render --input " + (tmp / "nothing").string() +
                       " --out " + (tmp / "bad.png").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("summary.json"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace semfuse
