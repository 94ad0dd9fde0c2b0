// End-to-end tests of `semfuse simulate` with `fuse` and `eval`: conventions of simulator,
// fusion and metrics agree; datasets are reproducible; bad arguments fail cleanly.
#include "common/test_data.h"
#include "core/feature_volume.h"
#include "io/dataset_reader.h"
#include "io/npz.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace semfuse {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

test::CommandResult cli(const std::string& args) {
  return test::runCommand(test::cliPath() + " " + args);
}

std::map<std::string, std::string> readTree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    files[fs::relative(e.path(), root).string()] = ss.str();
  }
  return files;
}

TEST(SimulateCli, PerfectSensorFusionRecoversObservedGroundTruthLabels) {
  TempDir tmp;
  const std::string sim = (tmp / "sim").string();
  // At 2.5 cm the rooms' thin parts (2–3 cm boards, panes, table tops) span whole voxels, so
  // what remains is convention: fusion samples sd at voxel centres, the ground truth takes the
  // majority label of each voxel. (At 5 cm the same check gives 0.90–0.94 over seeds 1, 2, 3,
  // 11: parts thinner than a voxel and the band reaching behind them into the wall.)
  auto r = cli("simulate -q --scenes 1 --frames 40 --sensors perfect --seed 11 --voxel-size 0.025 "
               "--preview --out " + sim);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path scene = tmp / "sim" / "scene_0000";
  for (const char* f : {"dataset.json", "ground_truth.npz", "scene.ply", "preview/layout.png",
                        "preview/perfect.png"})
    EXPECT_TRUE(fs::exists(scene / f)) << f;
  EXPECT_TRUE(fs::exists(tmp / "sim" / "splits.json"));

  r = cli("fuse -q --dataset " + scene.string() + " --voxel-size 0.025 --out " + (tmp / "fused").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = cli("eval --pred " + (tmp / "fused").string() + " --gt " + scene.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(tmp / "fused" / "metrics.json");
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_GT(m["observed_occupied"].get<int64_t>(), 1000);
  EXPECT_GE(m["sa_observed"].get<double>(), 0.95) << r.output;
  // Classic fusion does not complete interiors: SA over all occupied voxels is lower.
  EXPECT_LT(m["sa"].get<double>(), m["sa_observed"].get<double>());
}

TEST(SimulateCli, SameSeedGivesByteIdenticalDatasets) {
  TempDir tmp;
  const std::string args = "simulate -q --scenes 2 --frames 6 --sensors kinect,stereo-sgbm@15 --seed 5 --out ";
  ASSERT_EQ(cli(args + (tmp / "a").string()).exit_code, 0);
  ASSERT_EQ(cli(args + (tmp / "b").string()).exit_code, 0);
  const auto a = readTree(tmp / "a"), b = readTree(tmp / "b");
  ASSERT_GT(a.size(), 20u);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs";
  }
  const auto c = [&] {
    EXPECT_EQ(cli("simulate -q --scenes 2 --frames 6 --sensors kinect,stereo-sgbm@15 --seed 6 --out " + (tmp / "c").string()).exit_code, 0);
    return readTree(tmp / "c");
  }();
  EXPECT_NE(a.at("scene_0000/kinect/depth/000000.png"), c.at("scene_0000/kinect/depth/000000.png"));
  // The slower stereo sensor sees every second pose.
  const core::Dataset ds = io::openDataset((tmp / "a" / "scene_0000").string());
  EXPECT_EQ(ds.sensor("kinect").size(), 6u);
  EXPECT_EQ(ds.sensor("stereo-sgbm").size(), 3u);
  EXPECT_TRUE(ds.ground_truth.has_value());
}

TEST(SimulateCliBadInput, UnknownSensorModelAndBadArguments) {
  TempDir tmp;
  const std::string out = " --out " + (tmp / "out").string();
  auto r = cli("simulate --sensors lidar" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("lidar"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("kinect"), std::string::npos) << r.output;
  r = cli("simulate --sensors kinect:12x" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("resolution"), std::string::npos) << r.output;
  r = cli("simulate --split 0.5,0.5,0.5" + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--split"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

}  // namespace
}  // namespace semfuse

namespace semfuse {
namespace {

TEST(FuseCli, StereoFeaturesMatchBetterOnTheSurfaceThanInFreeSpace) {
  TempDir tmp;
  const std::string sim = (tmp / "sim").string();
  ASSERT_EQ(cli("simulate -q --scenes 1 --frames 6 --sensors stereo-sgbm --seed 4 --out " + sim).exit_code, 0);
  const auto r = cli("fuse -q --features --dataset " + sim + "/scene_0000 --out " + (tmp / "f").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto npz = io::readNpz((tmp / "f" / "volumes.npz").string());
  const io::NpyArray& a = npz.at("sensor_stereo-sgbm_features");
  ASSERT_EQ(a.shape.size(), 4u);
  constexpr int F = core::kNumFeatures;
  ASSERT_EQ(a.shape[3], F);
  const auto f = a.as<float>();
  const auto tsdf = npz.at("sensor_stereo-sgbm_tsdf").as<float>();
  const auto weight = npz.at("sensor_stereo-sgbm_weight").as<float>();
  const auto count = npz.at("sensor_stereo-sgbm_count").as<uint32_t>();
  double near_sum = 0, free_sum = 0;
  int64_t near_n = 0, free_n = 0;
  for (size_t v = 0; v < count.size(); ++v) {
    if (count[v] == 0) {
      for (int k = 0; k < F; ++k) ASSERT_EQ(f[v * F + k], 0.f);
      continue;
    }
    const float ncc = f[v * F + core::kNccFeatures.first];
    ASSERT_GE(ncc, -1.f);
    ASSERT_LE(ncc, 1.f);
    if (weight[v] > 0 && std::abs(tsdf[v]) < 0.02f) {
      near_sum += ncc;
      ++near_n;
    } else if (weight[v] == 0) {
      free_sum += ncc;
      ++free_n;
    }
  }
  ASSERT_GT(near_n, 1000);
  ASSERT_GT(free_n, 1000);
  // At a voxel on the measured surface the left and right patches show the same texture.
  EXPECT_GT(near_sum / near_n, free_sum / free_n + 0.1)
      << "near " << near_sum / near_n << " free " << free_sum / free_n;
}

}  // namespace
}  // namespace semfuse

namespace semfuse {
namespace {

TEST(SimulateCli, NoisyKinectRecordsItsOutliers) {
  TempDir tmp;
  const std::string sim = (tmp / "sim").string();
  ASSERT_EQ(cli("simulate -q --scenes 1 --frames 10 --sensors kinect,noisy-kinect --seed 9 --out " + sim).exit_code, 0);
  const core::Dataset ds = io::openDataset(sim + "/scene_0000");
  const core::SensorStream& noisy = ds.sensor("noisy-kinect");
  int64_t valid = 0, outliers = 0;
  for (size_t i = 0; i < noisy.size(); ++i) {
    const core::Frame f = noisy.load(i);
    ASSERT_FALSE(f.outlier_mask.empty());
    for (size_t p = 0; p < f.depth_m.size(); ++p) {
      const bool out = f.outlier_mask.data()[p] != 0;
      if (out) {
        EXPECT_GT(f.depth_m.data()[p], 0.f);  // outliers are valid-looking depth
      }
      valid += f.depth_m.data()[p] > 0;
      outliers += out;
    }
  }
  ASSERT_GT(valid, 100000);
  EXPECT_NEAR(static_cast<double>(outliers) / valid, 0.01, 0.002);
  EXPECT_TRUE(ds.sensor("kinect").load(0).outlier_mask.empty());
}

}  // namespace
}  // namespace semfuse
