// End-to-end tests of `semfuse train` and `semfuse reconstruct`: outputs, the training log and
// checkpoints, and clear errors for mismatched models and data.
#include "common/test_data.h"
#include "io/npz.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

namespace semfuse {
namespace {

namespace fs = std::filesystem;

test::CommandResult cli(const std::string& args) { return test::runCommand(test::cliPath() + " " + args); }

nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

/// One tiny generated room with a Kinect and a stereo pair, and a model trained for 2 epochs.
class ReconstructCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    auto r = cli("simulate --scenes 1 --seed 9 --frames 20 --width 96 --height 72 --voxel-size 0.1"
                 " --sensors kinect,stereo-sgbm --split 1,0,0 -q --out " + data());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    r = cli("train --data " + data() + " --sensors kinect,stereo-sgbm --features d,g,n --epochs 2"
            " --iterations 3 --crop 16 --batch 2 --seed 4 -q --out " + model());
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string data() { return (dir_->path() / "data").string(); }
  static std::string scene() { return data() + "/scene_0000"; }
  static std::string model() { return (dir_->path() / "model.pt").string(); }
  static test::TempDir* dir_;
};
test::TempDir* ReconstructCli::dir_ = nullptr;

TEST_F(ReconstructCli, TrainWritesCheckpointAndLogsWithTheSeed) {
  ASSERT_TRUE(fs::exists(model()));
  const nlohmann::json log = readJson(model() + ".log.json");
  EXPECT_EQ(log["seed"], 4);
  EXPECT_EQ(log["epochs_done"], 2);
  EXPECT_EQ(log["log"].size(), 2u);
  EXPECT_EQ(log["options"]["features"], "d,g,n");
  std::ifstream csv(model() + ".log.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("epoch,steps,loss", 0), 0u);
  // Starting over needs --force; resuming a finished run with more epochs continues it.
  EXPECT_NE(cli("train --data " + data() + " --out " + model() + " -q").exit_code, 0);
  const std::string copy = (dir_->path() / "copy.pt").string();
  fs::copy_file(model(), copy);
  const auto r = cli("train --resume --out " + copy + " --epochs 3 -q");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(readJson(copy + ".log.json")["epochs_done"], 3);
}

TEST_F(ReconstructCli, ResumingAFinishedRunNeedsNoData) {
  // A run trained on a copy of the data that is gone afterwards: resuming it as it stands is a
  // no-op that leaves the checkpoint alone; asking for more epochs needs the data again.
  const fs::path moved = dir_->path() / "moved-data";
  fs::copy(data(), moved, fs::copy_options::recursive);
  const std::string run = (dir_->path() / "finished.pt").string();
  auto r = cli("train --data " + moved.string() + " --sensors kinect --epochs 1 --iterations 2 --crop 16"
               " --batch 1 --seed 5 -q --out " + run);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fs::remove_all(moved);
  const auto written = fs::last_write_time(run);
  const auto size = fs::file_size(run);
  r = cli("train --resume --out " + run);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("already trained (1 of 1 epochs)"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(run), written);
  EXPECT_EQ(fs::file_size(run), size);
  r = cli("train --resume --out " + run + " --epochs 2 -q");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("moved-data"), std::string::npos) << r.output;
  EXPECT_EQ(readJson(run + ".log.json")["epochs_done"], 1);
}

TEST_F(ReconstructCli, ReconstructWritesLabelsProbabilitiesConfidencesMeshes) {
  const fs::path out = dir_->path() / "rec";
  const auto r = cli("reconstruct --dataset " + scene() + " --model " + model() + " -q --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto v = io::readNpz((out / "volumes.npz").string());
  const auto dims = v.at("dims").as<int32_t>();
  const int64_t n = int64_t(dims[0]) * dims[1] * dims[2];
  EXPECT_EQ(v.at("labels").numElements(), n);
  const auto p = v.at("probabilities").as<float>();
  ASSERT_EQ(int64_t(p.size()), n * 12);
  for (int64_t i = 0; i < n; i += 97) {
    double sum = 0;
    for (int k = 0; k < 12; ++k) sum += p[i * 12 + k];
    ASSERT_NEAR(sum, 1.0, 1e-4);
  }
  EXPECT_EQ(v.at("confidence_kinect").numElements(), n);
  EXPECT_EQ(v.at("confidence_stereo-sgbm").numElements(), n);
  EXPECT_TRUE(fs::exists(out / "confidence_kinect.png"));
  const nlohmann::json s = readJson(out / "summary.json");
  EXPECT_EQ(s["seed"], 4);
  EXPECT_EQ(s["sensors"].size(), 2u);
  EXPECT_EQ(s["tiles"]["count"], 1);  // a room fits: untiled, and it holds data
  EXPECT_EQ(s["tiles"]["without_data"], 0);
  for (const auto& m : s["meshes"]) {
    EXPECT_TRUE(m["watertight"].get<bool>()) << m["file"];
    EXPECT_TRUE(fs::exists(out / m["file"].get<std::string>()));
  }
  const auto e = cli("eval --pred " + out.string() + " --gt " + scene());
  EXPECT_EQ(e.exit_code, 0) << e.output;
  EXPECT_TRUE(fs::exists(out / "metrics.json"));
}

TEST_F(ReconstructCli, MismatchedModelsAndDataAreClearErrorsWithoutOutput) {
  const fs::path out = dir_->path() / "bad";
  auto expect_error = [&](const std::string& args, const std::string& needle) {
    const auto r = cli("reconstruct " + args + " --out " + out.string());
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  };
  expect_error("--dataset " + scene() + " --model " + (dir_->path() / "missing.pt").string(), "missing.pt");
  const fs::path garbage = dir_->path() / "garbage.pt";
  std::ofstream(garbage) << "junk";
  expect_error("--dataset " + scene() + " --model " + garbage.string(), "garbage.pt");
  // The learned model has confidences for kinect and stereo-sgbm only.
  expect_error("--dataset " + scene() + " --model " + model() + " --sensors kinect", "exactly the sensors");
  // The built-in room has a 'perfect' sensor only.
  expect_error("--dataset builtin:room --model " + model(), "no sensor 'kinect'");
}

TEST_F(ReconstructCli, BoundsSetTheGridAndABadBoxIsAnErrorWithoutOutput) {
  const fs::path out = dir_->path() / "cropped";
  const auto r = cli("reconstruct --dataset " + scene() + " --model " + model() +
                     " --bounds 0.5,0.5,0,2.5,2,1.5 -q --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json g = readJson(out / "summary.json")["grid"];
  EXPECT_EQ(g["dims"], nlohmann::json::array({20, 15, 15}));  // 2 × 1.5 × 1.5 m at 0.1 m
  EXPECT_NEAR(g["origin_m"][0].get<double>(), 0.55, 1e-9);
  EXPECT_NEAR(g["origin_m"][1].get<double>(), 0.55, 1e-9);
  EXPECT_NEAR(g["origin_m"][2].get<double>(), 0.05, 1e-9);
  EXPECT_EQ(io::readNpz((out / "volumes.npz").string()).at("labels").as<uint8_t>().size(), 20u * 15 * 15);
  const fs::path bad = dir_->path() / "bad-box";
  for (const std::string box : {"0,0,0,1,1", "0,0,2,1,1,1", "0,0,0,nan,1,1"}) {
    const auto e = cli("reconstruct --dataset " + scene() + " --model " + model() + " --bounds " + box +
                       " --out " + bad.string());
    EXPECT_NE(e.exit_code, 0) << box;
    EXPECT_NE(e.output.find("--bounds"), std::string::npos) << e.output;
    EXPECT_FALSE(fs::exists(bad)) << box;
  }
}

TEST_F(ReconstructCli, ModelOfOtherClassesIsRejected) {
  SEMFUSE_REQUIRE_DATA("7scenes-50");  // K = 2 (occupied/free) against the model's K = 12
  const fs::path out = dir_->path() / "k";
  const auto r = cli("reconstruct --dataset " + test::sharedData("7scenes-50").string() + " --model " +
                     model() + " --out " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("K = 2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(ReconstructCli, RealDepthWithoutSemanticsGetsTheShippedGeometryModel) {
  SEMFUSE_REQUIRE_DATA("7scenes-50");
  const std::string frames = test::sharedData("7scenes-50").string();
  const fs::path out = dir_->path() / "7scenes", input = dir_->path() / "7scenes-input";
  const std::string args = "reconstruct --dataset " + frames + " -q --out " + out.string();
  const auto r = cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json s = readJson(out / "summary.json");
  EXPECT_EQ(fs::path(s["model"]["path"].get<std::string>()).filename(), "kinect.geometry.pt");
  EXPECT_EQ(s["classes"], nlohmann::json::array({"occupied"}));
  EXPECT_EQ(s["command"], "semfuse " + args);  // the command as given, to run it again
  // The box is what the frames observed, so the network sees unobserved context past its faces.
  EXPECT_EQ(s["tiles"]["border_voxels"], 16);
  // Against the fused input of the same frames on the same grid: what the frames saw occupied
  // stays occupied and what they saw free stays free (the shipped model keeps 97.1 % / 98.8 %).
  ASSERT_EQ(cli("fuse --dataset " + frames + " --voxel-size 0.05 -q --out " + input.string()).exit_code, 0);
  const auto net = io::readNpz((out / "volumes.npz").string()).at("labels").as<uint8_t>();
  const auto fused = io::readNpz((input / "volumes.npz").string()).at("labels").as<uint8_t>();
  ASSERT_EQ(net.size(), fused.size());
  int64_t occupied = 0, kept_occupied = 0, free = 0, kept_free = 0;
  for (size_t i = 0; i < net.size(); ++i) {
    if (fused[i] == 0) ++occupied, kept_occupied += net[i] == 0;
    if (fused[i] == 1) ++free, kept_free += net[i] == 1;
  }
  ASSERT_GT(occupied, 1000);
  EXPECT_GT(double(kept_occupied) / occupied, 0.95);
  EXPECT_GT(double(kept_free) / free, 0.98);
  // What no frame saw is not walled in: the shipped model labels 12.6 % of it occupied (a model
  // trained on every frame against the full ground truth, without the border, 47.6 %: walls on
  // the box's faces and a solid block around the scan; with the border, 34.9 %).
  const auto count = io::readNpz((out / "volumes.npz").string()).at("count").as<float>();
  int64_t unobserved = 0, unobserved_occupied = 0;
  for (size_t i = 0; i < net.size(); ++i)
    if (count[i] == 0) ++unobserved, unobserved_occupied += net[i] == 0;
  ASSERT_GT(unobserved, 100000);
  EXPECT_LT(double(unobserved_occupied) / unobserved, 0.2);
}

}  // namespace
}  // namespace semfuse
