#include "io/native_dataset.h"

#include <gtest/gtest.h>

#include <iterator>
#include <nlohmann/json.hpp>

#include "common/test_data.h"
#include "core/error.h"
#include "io/dataset_reader.h"
#include "io/image_io.h"
#include "io/npz.h"
#include "io_fixtures.h"

namespace semfuse::io {
namespace {

namespace fs = std::filesystem;
using testing::expectThrowContaining;
using testing::makePose;
using testing::writeText;
using testing::writeU16Png;

const std::vector<std::string> kClasses = {"wall", "floor", "chair"};

/// Deterministic frame content for sensor `s`, frame `i` of a width × height camera: depth and
/// intensity, plus colour, labels and label probabilities (`semantic`) or a right image.
core::Frame makeFrame(int s, size_t i, int width, int height, bool semantic) {
  core::Frame f;
  f.depth_m = core::DepthImage(width, height);
  f.intensity = core::GrayImage(width, height, 1);
  f.right_intensity = core::GrayImage(width, height, 1);
  f.color = core::ColorImage(width, height, 3);
  f.labels = core::LabelImage(width, height);
  f.label_probs = core::Image<float>(width, height, static_cast<int>(kClasses.size()));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const int k = static_cast<int>(u + width * v + 100 * i + 1000 * s);
      // Exactly representable at depth_scale 5000 (0.2 mm steps); some invalid pixels.
      f.depth_m(u, v) = k % 11 == 0 ? 0.f : static_cast<float>((2000 + k) / 5000.0);
      f.intensity(u, v) = static_cast<uint8_t>(k % 256);
      f.right_intensity(u, v) = static_cast<uint8_t>((k * 3) % 256);
      for (int c = 0; c < 3; ++c) f.color(u, v, c) = static_cast<uint8_t>((k + 80 * c) % 256);
      f.labels(u, v) = k % 5 == 4 ? core::kNoLabel : static_cast<uint16_t>(k % 3);
      for (int c = 0; c < 3; ++c) f.label_probs(u, v, c) = static_cast<float>((k + c) % 7) / 7.f;
    }
  if (semantic) {
    f.right_intensity = {};
  } else {
    f.color = {};
    f.labels = {};
    f.label_probs = {};
  }
  return f;
}

/// Two sensors with different resolutions, frame rates and image sets, plus ground truth.
core::Dataset makeDataset() {
  core::Dataset d;
  d.name = "test-room";
  d.labels.classes = kClasses;
  d.bounds_m = std::make_pair(Eigen::Vector3d(-1, -2, 0), Eigen::Vector3d(3, 4, 2.5));
  {
    core::SensorInfo info{"kinect", "kinect", {30.5, 31.25, 10.5, 7.5, 20, 15}, 30, 0};
    std::vector<double> ts;
    std::vector<core::RigidTransform> poses;
    for (int i = 0; i < 3; ++i) {
      ts.push_back(0.1 + i / 30.0);
      poses.push_back(core::RigidTransform::fromMatrix(
          makePose(0.2 * i, Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(i, 0.5, 1.5)), "t"));
    }
    d.sensors.emplace_back(info, ts, poses,
                           [](size_t i) { return makeFrame(0, i, 20, 15, /*semantic=*/true); });
  }
  {
    core::SensorInfo info{"stereo sgbm", "stereo-sgbm", {12.5, 12.5, 4.5, 3.5, 10, 8}, 7.5, 0.12};
    std::vector<double> ts = {0.0, 0.4};
    std::vector<core::RigidTransform> poses = {
        core::RigidTransform(),
        core::RigidTransform::fromMatrix(
            makePose(-0.7, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 2)), "t")};
    d.sensors.emplace_back(info, ts, poses,
                           [](size_t i) { return makeFrame(1, i, 10, 8, /*semantic=*/false); });
  }
  core::Grid g;
  g.origin_m = Eigen::Vector3d(-0.975, -1.975, 0.025);
  g.voxel_size_m = 0.05;
  g.dims = Eigen::Vector3i(4, 3, 2);
  core::LabelVolume gt(g);
  for (size_t i = 0; i < gt.labels.size(); ++i)
    gt.labels[i] = i % 6 == 5 ? core::kUnknownLabel : static_cast<uint8_t>(i % 4);
  d.ground_truth = gt;
  return d;
}

template <typename T>
void expectSameImage(const core::Image<T>& a, const core::Image<T>& b, const char* what) {
  EXPECT_EQ(a.width(), b.width()) << what;
  EXPECT_EQ(a.height(), b.height()) << what;
  EXPECT_EQ(a.channels(), b.channels()) << what;
  EXPECT_TRUE(a.storage() == b.storage()) << what;
}

TEST(NativeDataset, WriteReadRoundTripsEverything) {
  test::TempDir tmp;
  const core::Dataset in = makeDataset();
  const std::string dir = (tmp / "scene").string();
  std::vector<std::pair<size_t, size_t>> calls;
  writeNativeDataset(in, dir, 5000,
                     [&](size_t done, size_t total) { calls.emplace_back(done, total); });
  ASSERT_EQ(calls.size(), 5u);
  EXPECT_EQ(calls.back(), std::make_pair(size_t(5), size_t(5)));
  // No staging directory is left beside the result.
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);

  EXPECT_EQ(detectDatasetFormat(dir), DatasetFormat::kNative);
  const core::Dataset out = openDataset(dir);
  EXPECT_EQ(out.name, in.name);
  EXPECT_EQ(out.root, dir);
  EXPECT_EQ(out.labels.classes, in.labels.classes);
  ASSERT_TRUE(out.bounds_m.has_value());
  EXPECT_EQ(out.bounds_m->first, in.bounds_m->first);
  EXPECT_EQ(out.bounds_m->second, in.bounds_m->second);
  ASSERT_EQ(out.sensors.size(), 2u);
  for (size_t s = 0; s < 2; ++s) {
    const core::SensorStream& a = in.sensors[s];
    const core::SensorStream& b = out.sensors[s];
    EXPECT_EQ(b.info().name, a.info().name);
    EXPECT_EQ(b.info().model, a.info().model);
    EXPECT_EQ(b.info().frame_rate_hz, a.info().frame_rate_hz);
    EXPECT_EQ(b.info().stereo_baseline_m, a.info().stereo_baseline_m);
    const core::PinholeIntrinsics &ka = a.info().intrinsics, &kb = b.info().intrinsics;
    EXPECT_EQ(kb.fx, ka.fx);
    EXPECT_EQ(kb.fy, ka.fy);
    EXPECT_EQ(kb.cx, ka.cx);
    EXPECT_EQ(kb.cy, ka.cy);
    EXPECT_EQ(kb.width, ka.width);
    EXPECT_EQ(kb.height, ka.height);
    ASSERT_EQ(b.size(), a.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(b.timestamp(i), a.timestamp(i));
      EXPECT_TRUE(b.pose(i).matrix().isApprox(a.pose(i).matrix(), 1e-12));
      const core::Frame fa = a.load(i), fb = b.load(i);
      expectSameImage(fb.depth_m, fa.depth_m, "depth");
      expectSameImage(fb.intensity, fa.intensity, "intensity");
      expectSameImage(fb.right_intensity, fa.right_intensity, "right");
      expectSameImage(fb.color, fa.color, "colour");
      expectSameImage(fb.labels, fa.labels, "labels");
      expectSameImage(fb.label_probs, fa.label_probs, "label_probs");
    }
  }
  // Asked for what fusion reads, the reader skips the images and the outlier masks.
  for (const core::SensorStream& s : out.sensors) {
    const core::Frame all = s.load(1), fused = s.load(1, core::FrameParts::forFusion(false));
    expectSameImage(fused.depth_m, all.depth_m, "depth");
    expectSameImage(fused.labels, all.labels, "labels");
    expectSameImage(fused.label_probs, all.label_probs, "label_probs");
    EXPECT_TRUE(fused.intensity.empty() && fused.color.empty() && fused.right_intensity.empty() &&
                fused.outlier_mask.empty());
    const core::Frame with_images = s.load(1, core::FrameParts::forFusion(true));
    expectSameImage(with_images.intensity, all.intensity, "intensity");
    expectSameImage(with_images.right_intensity, all.right_intensity, "right");
  }
  EXPECT_FALSE(out.sensors[0].load(1).intensity.empty());
  EXPECT_TRUE(out.sensors[1].load(0).color.empty());
  EXPECT_TRUE(out.sensors[0].load(0).right_intensity.empty());
  ASSERT_TRUE(out.ground_truth.has_value());
  EXPECT_EQ(out.ground_truth->grid, in.ground_truth->grid);
  EXPECT_EQ(out.ground_truth->labels, in.ground_truth->labels);

  // The ground truth is a NumPy-readable (nz, ny, nx) uint8 array.
  const auto npz = readNpz((fs::path(dir) / "ground_truth.npz").string());
  EXPECT_EQ(npz.at("labels").shape, (std::vector<int64_t>{2, 3, 4}));
  EXPECT_EQ(npz.at("labels").dtype, "<u1");
  EXPECT_EQ(npz.count("visible"), 0u);  // no visibility mask given, none written
  EXPECT_TRUE(out.ground_truth_visible.empty());
  // Sensor names with spaces get a safe folder name.
  const auto doc = nlohmann::json::parse(std::ifstream(fs::path(dir) / "dataset.json"));
  EXPECT_EQ(doc["sensors"][1]["folder"], "stereo_sgbm");
  EXPECT_EQ(doc["format"], "semfuse-native");
  EXPECT_EQ(doc["version"], 1);
}

TEST(NativeDataset, WriterRefusesExistingDirectoryAndLeavesNothingOnFailure) {
  test::TempDir tmp;
  core::Dataset d = makeDataset();
  fs::create_directory(tmp / "exists");
  expectThrowContaining<core::IoError>([&] { writeNativeDataset(d, (tmp / "exists").string()); },
                                       {"exists", "already exists"});
  // A frame that fails to load aborts the write without leaving a partial dataset.
  core::SensorInfo info = d.sensors[0].info();
  d.sensors[0] = core::SensorStream(info, {0, 1}, {core::RigidTransform(), core::RigidTransform()},
                                    [](size_t i) -> core::Frame {
                                      if (i == 1) throw core::IoError("frame1.png", "boom");
                                      return makeFrame(0, i, 20, 15, true);
                                    });
  EXPECT_THROW(writeNativeDataset(d, (tmp / "out").string()), core::IoError);
  EXPECT_FALSE(fs::exists(tmp / "out"));
  // Only "exists" remains: the staging directory was removed.
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);
}

TEST(NativeDataset, WriterRejectsInconsistentFramesAndBadArguments) {
  test::TempDir tmp;
  core::Dataset d = makeDataset();
  core::SensorInfo info = d.sensors[1].info();
  d.sensors[1] =
      core::SensorStream(info, {0, 1}, {core::RigidTransform(), core::RigidTransform()},
                         [](size_t i) { return makeFrame(1, i, 10, 8, /*semantic=*/i == 0); });
  expectThrowContaining<std::invalid_argument>([&] { writeNativeDataset(d, (tmp / "a").string()); },
                                               {"stereo sgbm", "frame 1", "unlike frame 0"});
  EXPECT_FALSE(fs::exists(tmp / "a"));
  EXPECT_THROW(writeNativeDataset(makeDataset(), (tmp / "b").string(), 0), std::invalid_argument);
  core::Dataset no_baseline = makeDataset();
  no_baseline.sensors[1].info().stereo_baseline_m = 0;
  expectThrowContaining<std::invalid_argument>(
      [&] { writeNativeDataset(no_baseline, (tmp / "e").string()); },
      {"stereo sgbm", "stereo baseline"});
  core::Dataset no_classes = makeDataset();
  no_classes.labels.classes.clear();
  EXPECT_THROW(writeNativeDataset(no_classes, (tmp / "c").string()), std::invalid_argument);
  core::Dataset bad_gt = makeDataset();
  bad_gt.ground_truth->labels[0] = 7;  // K = 4
  expectThrowContaining<std::invalid_argument>(
      [&] { writeNativeDataset(bad_gt, (tmp / "d").string()); }, {"ground truth", "label 7"});
}

/// A minimal valid native dataset written by hand (documents the format for readers).
fs::path writeMinimal(const fs::path& dir) {
  writeText(dir / "dataset.json", R"({
  "format": "semfuse-native", "version": 1, "name": "mini", "classes": ["occupied"],
  "sensors": [{"name": "cam", "model": "real", "width": 4, "height": 3, "fx": 5, "fy": 5,
               "cx": 1.5, "cy": 1, "frame_rate_hz": 30, "depth_scale": 1000, "folder": "cam"}]
})");
  writeText(dir / "cam" / "trajectory.txt",
            "# t  m00 ... m33\n0.5 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n"
            "0.6 1 0 0 0.25  0 1 0 0  0 0 1 0  0 0 0 1\n");
  for (const char* f : {"000000.png", "000001.png"})
    writeU16Png(dir / "cam" / "depth" / f, 4, 3, [](int u, int v) { return 1000 + u + 10 * v; });
  return dir;
}

TEST(NativeDataset, ReadsAHandWrittenDataset) {
  test::TempDir tmp;
  const fs::path dir = writeMinimal(tmp / "mini");
  const core::Dataset d = readNativeDataset(dir.string());
  EXPECT_EQ(d.name, "mini");
  EXPECT_FALSE(d.ground_truth.has_value());
  EXPECT_FALSE(d.bounds_m.has_value());
  ASSERT_EQ(d.sensors.size(), 1u);
  EXPECT_EQ(d.sensors[0].info().stereo_baseline_m, 0);
  ASSERT_EQ(d.sensors[0].size(), 2u);
  EXPECT_EQ(d.sensors[0].timestamp(1), 0.6);
  EXPECT_EQ(d.sensors[0].pose(1).translation().x(), 0.25);
  EXPECT_EQ(d.sensors[0].load(1).depth_m(3, 2), static_cast<float>(1023 / 1000.0));
}

TEST(NativeDataset, BadInputNamesFileAndField) {
  test::TempDir tmp;
  const fs::path dir = writeMinimal(tmp / "mini");
  const std::string json_path = (dir / "dataset.json").string();
  auto read = [&] { readNativeDataset(dir.string()); };
  std::ifstream in(json_path);
  const nlohmann::json good = nlohmann::json::parse(in);
  auto withJson = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    writeText(json_path, j.dump());
  };

  writeText(json_path, "{ \"format\": \"semfuse-native\", ");
  expectThrowContaining<core::IoError>(read, {json_path, "invalid JSON"});
  withJson([](auto& j) { j["format"] = "other"; });
  expectThrowContaining<core::IoError>(read, {json_path, "\"format\" must be"});
  withJson([](auto& j) { j["version"] = 2; });
  expectThrowContaining<core::IoError>(read, {json_path, "\"version\" must be 1"});
  withJson([](auto& j) { j["sensors"][0].erase("fx"); });
  expectThrowContaining<core::IoError>(read, {json_path, "\"sensors[0].fx\" is missing"});
  withJson([](auto& j) { j["sensors"][0]["width"] = "four"; });
  expectThrowContaining<core::IoError>(read, {"\"sensors[0].width\" must be a positive integer"});
  withJson([](auto& j) { j["sensors"][0]["folder"] = "../elsewhere"; });
  expectThrowContaining<core::IoError>(read, {"\"sensors[0].folder\""});
  withJson([](auto& j) { j["classes"] = nlohmann::json::array(); });
  expectThrowContaining<core::IoError>(read, {"\"classes\""});
  withJson([](auto& j) { j["bounds"] = {{"min", {0, 0, 0}}, {"max", {1, -1, 1}}}; });
  expectThrowContaining<core::IoError>(read, {"\"bounds\"", "min must be below max"});
  withJson([](auto& j) { j["ground_truth"] = "gt.npz"; });
  expectThrowContaining<core::IoError>(read, {"gt.npz"});
  writeText(json_path, good.dump());
  EXPECT_NO_THROW(read());

  const std::string traj = (dir / "cam" / "trajectory.txt").string();
  writeText(traj, "0.5 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n0.6 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0\n");
  expectThrowContaining<core::IoError>(read, {traj, "line 2", "found 16 fields"});
  writeText(traj, "0.5 1.5 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n");
  expectThrowContaining<std::invalid_argument>(read, {traj + " line 1", "not a rigid transform"});
  writeText(traj,
            "0.5 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n0.4 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n");
  expectThrowContaining<core::IoError>(read, {traj, "line 2", "earlier"});
  writeText(traj, "# only a comment\n");
  expectThrowContaining<core::IoError>(read, {"no frames found in " + traj});
  writeText(traj,
            "0.5 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n0.6 1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1\n");

  writeU16Png(dir / "cam" / "depth" / "000001.png", 5, 3, [](int, int) { return 1; });
  const core::Dataset d = readNativeDataset(dir.string());
  expectThrowContaining<core::IoError>([&] { d.sensors[0].load(1); },
                                       {"000001.png", "image is 5x3, expected 4x3"});
  fs::remove(dir / "cam" / "depth" / "000001.png");
  expectThrowContaining<core::IoError>([&] { d.sensors[0].load(1); },
                                       {"000001.png", "file not found"});
  fs::create_directory(dir / "cam" / "color");
  expectThrowContaining<core::IoError>(
      [&] { readNativeDataset(dir.string()).sensors[0].load(0); },
      {(dir / "cam" / "color" / "000000.png").string(), "file not found"});
  fs::create_directory(dir / "cam" / "right");
  expectThrowContaining<core::IoError>(read, {"stereo_baseline_m", "right/"});

  expectThrowContaining<core::IoError>([&] { readNativeDataset((tmp / "none").string()); },
                                       {"none", "directory not found"});
  fs::create_directory(tmp / "empty");
  expectThrowContaining<core::IoError>([&] { readNativeDataset((tmp / "empty").string()); },
                                       {"dataset.json", "file not found"});
}

TEST(NativeDataset, PixelLabelsAndDepthScaleAreRangeChecked) {
  test::TempDir tmp;
  const fs::path dir = writeMinimal(tmp / "mini");
  core::LabelImage labels(4, 3);  // "occupied" is the only class: label 0 or 65535
  labels(2, 1) = 5;
  fs::create_directories(dir / "cam" / "labels");
  for (const char* f : {"000000.png", "000001.png"})
    writeLabelPng((dir / "cam" / "labels" / f).string(), labels);
  const core::Dataset d = readNativeDataset(dir.string());
  expectThrowContaining<core::IoError>([&] { d.sensors[0].load(0); },
                                       {"000000.png", "pixel (2, 1) has label 5"});
  core::Dataset bad = makeDataset();
  core::SensorInfo info = bad.sensors[0].info();
  bad.sensors[0] = core::SensorStream(info, {0}, {core::RigidTransform()}, [](size_t) {
    core::Frame f = makeFrame(0, 0, 20, 15, true);
    f.labels(3, 4) = 3;  // three classes: 0..2
    return f;
  });
  expectThrowContaining<std::invalid_argument>(
      [&] { writeNativeDataset(bad, (tmp / "out").string()); }, {"frame 0", "has label 3"});

  std::ifstream in(dir / "dataset.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["sensors"][0]["depth_scale"] = 1e-300;
  writeText(dir / "dataset.json", j.dump());
  expectThrowContaining<core::IoError>([&] { readNativeDataset(dir.string()); },
                                       {"\"sensors[0].depth_scale\""});
}

TEST(NativeDataset, VisibilityMaskRoundTripsAndMustMatchTheLabels) {
  test::TempDir tmp;
  core::Dataset in = makeDataset();
  in.ground_truth_visible.assign(in.ground_truth->labels.size(), 0);
  for (size_t i = 0; i < in.ground_truth_visible.size(); i += 3) in.ground_truth_visible[i] = 1;
  const std::string dir = (tmp / "vis").string();
  writeNativeDataset(in, dir);
  const core::Dataset out = readNativeDataset(dir);
  EXPECT_EQ(out.ground_truth_visible, in.ground_truth_visible);
  const auto visible = out.visibleGroundTruth();
  ASSERT_TRUE(visible.has_value());
  for (size_t i = 0; i < visible->labels.size(); ++i)
    ASSERT_EQ(visible->labels[i], i % 3 == 0 ? in.ground_truth->labels[i] : core::kUnknownLabel);

  core::Dataset bad = makeDataset();
  bad.ground_truth_visible.assign(5, 1);
  EXPECT_THROW(writeNativeDataset(bad, (tmp / "bad").string()), std::invalid_argument);
  EXPECT_THROW(bad.visibleGroundTruth(), std::invalid_argument);
  // A file whose mask has another shape is rejected, naming it.
  const auto arrays = readNpz(dir + "/ground_truth.npz");
  NpzWriter npz;
  npz.add("labels", arrays.at("labels").shape, arrays.at("labels").as<uint8_t>());
  npz.add("origin", {3}, arrays.at("origin").as<double>());
  npz.add("voxel_size", {1}, arrays.at("voxel_size").as<double>());
  npz.add("visible", {2}, std::vector<uint8_t>{1, 0});
  npz.write(dir + "/ground_truth.npz");
  expectThrowContaining<core::IoError>([&] { readNativeDataset(dir); }, {"ground_truth.npz", "\"visible\""});
}

TEST(NativeDataset, GroundTruthWithOutOfRangeLabelsIsRejected) {
  test::TempDir tmp;
  const fs::path dir = writeMinimal(tmp / "mini");
  NpzWriter npz;
  npz.add("labels", {1, 1, 3}, std::vector<uint8_t>{0, 255, 2});  // K = 2: label 2 invalid
  npz.add("origin", {3}, std::vector<double>{0, 0, 0});
  npz.add("voxel_size", {1}, std::vector<double>{0.05});
  npz.write((dir / "gt.npz").string());
  std::ifstream in(dir / "dataset.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j["ground_truth"] = "gt.npz";
  writeText(dir / "dataset.json", j.dump());
  expectThrowContaining<core::IoError>([&] { readNativeDataset(dir.string()); },
                                       {"gt.npz", "voxel 2 has label 2"});
  NpzWriter wrong;
  wrong.add("labels", {1, 1, 3}, std::vector<float>{0, 1, 0});
  wrong.add("origin", {3}, std::vector<double>{0, 0, 0});
  wrong.add("voxel_size", {1}, std::vector<double>{0.05});
  wrong.write((dir / "gt.npz").string());
  expectThrowContaining<core::IoError>([&] { readNativeDataset(dir.string()); },
                                       {"gt.npz", "\"labels\" must be <u1"});
}

}  // namespace
}  // namespace semfuse::io
