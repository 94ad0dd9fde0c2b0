#include "io/seven_scenes.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/test_data.h"
#include "core/error.h"
#include "io/dataset_reader.h"
#include "io/image_io.h"
#include "io_fixtures.h"

namespace semfuse::io {
namespace {

namespace fs = std::filesystem;
using testing::expectThrowContaining;
using testing::makePose;
using testing::matrixText;
using testing::writeText;
using testing::writeU16Png;
using testing::writeU8Image;

constexpr int kW = 64, kH = 48;

/// Depth of fixture frame n at pixel (u, v), millimetres; 0 and 65535 mark invalid pixels.
uint16_t fixtureDepthMm(int n, int u, int v) {
  if (u == 0 && v == 0) return 0;
  if (u == 1 && v == 0) return 65535;
  return static_cast<uint16_t>(500 + 100 * n + u + kW * v);
}

Eigen::Matrix4d fixturePose(int n) {
  return makePose(0.1 * n + 0.2, Eigen::Vector3d(1, 2, 3 + n), Eigen::Vector3d(0.5 * n, -1, 2));
}

/// A 7-Scenes sequence in `dir` (frames in `frames_subdir`), frames numbered `numbers`.
void writeSequence(const fs::path& dir, const std::string& frames_subdir,
                   const std::vector<int>& numbers, bool with_intrinsics) {
  const fs::path frames = frames_subdir.empty() ? dir : dir / frames_subdir;
  for (int n : numbers) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame-%06d", n);
    writeU16Png(frames / (std::string(stem) + ".depth.png"), kW, kH,
                [n](int u, int v) { return fixtureDepthMm(n, u, v); });
    writeText(frames / (std::string(stem) + ".pose.txt"), matrixText(fixturePose(n)));
    // Colour: PNG for even frames (lossless: checked exactly), none for odd ones.
    if (n % 2 == 0)
      writeU8Image(frames / (std::string(stem) + ".color.png"), kW, kH, 3,
                   [n](int u, int v, int c) { return (u + 2 * v + 50 * c + n) % 256; });
  }
  if (with_intrinsics)
    writeText(dir / "camera-intrinsics.txt",
              " 5.00000000e+02\t 0.00000000e+00\t 3.05000000e+01\t\n"
              " 0.00000000e+00\t 5.10000000e+02\t 2.32500000e+01\t\n"
              " 0.00000000e+00\t 0.00000000e+00\t 1.00000000e+00\t\n");
}

TEST(SevenScenes, ReadsFramesSortedByNumberWithPosesDepthAndIntrinsics) {
  test::TempDir tmp;
  const fs::path dir = tmp / "chess-seq";
  writeSequence(dir, "rgbd-frames", {10, 2, 1}, /*with_intrinsics=*/true);
  const core::Dataset d = readSevenScenes(dir.string());
  EXPECT_EQ(d.name, "chess-seq");
  EXPECT_EQ(d.labels.classes, std::vector<std::string>{"occupied"});
  EXPECT_EQ(d.labels.numLabels(), 2);
  ASSERT_EQ(d.sensors.size(), 1u);
  const core::SensorStream& s = d.sensors[0];
  EXPECT_EQ(s.info().name, "kinect");
  EXPECT_EQ(s.info().model, "real");
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_EQ(k.fx, 500);
  EXPECT_EQ(k.fy, 510);
  EXPECT_EQ(k.cx, 30.5);
  EXPECT_EQ(k.cy, 23.25);
  EXPECT_EQ(k.width, kW);
  EXPECT_EQ(k.height, kH);
  ASSERT_EQ(s.size(), 3u);
  const int numbers[] = {1, 2, 10};
  for (size_t i = 0; i < 3; ++i) {
    const int n = numbers[i];
    EXPECT_DOUBLE_EQ(s.timestamp(i), n / 30.0);
    EXPECT_TRUE(s.pose(i).matrix().isApprox(fixturePose(n), 1e-12)) << i;
    const core::Frame f = s.load(i);
    EXPECT_EQ(f.depth_m(0, 0), 0.f);
    EXPECT_EQ(f.depth_m(1, 0), 0.f);
    for (int v = 0; v < kH; v += 7)
      for (int u = 2; u < kW; u += 5)
        ASSERT_EQ(f.depth_m(u, v), static_cast<float>(fixtureDepthMm(n, u, v) / 1000.0));
    if (n % 2 == 0) {
      ASSERT_EQ(f.color.width(), kW);
      EXPECT_EQ(f.color(3, 4, 0), (3 + 8 + 100 + n) % 256);  // file is BGR: red is channel 2
      EXPECT_EQ(f.color(3, 4, 2), (3 + 8 + n) % 256);
      EXPECT_EQ(f.intensity.storage(), toGray(f.color).storage());
    } else {
      EXPECT_TRUE(f.color.empty());
      EXPECT_TRUE(f.intensity.empty());
    }
  }
}

TEST(SevenScenes, FramesDirectlyInTheFolderDefaultIntrinsicsAndJpegColour) {
  test::TempDir tmp;
  writeSequence(tmp.path(), "", {0}, /*with_intrinsics=*/false);
  // Colour of another size is resized to the depth size (nearest), as JPEG.
  fs::remove(tmp / "frame-000000.color.png");
  writeU8Image(tmp / "frame-000000.color.jpg", 2 * kW, 2 * kH, 3, [](int, int, int) { return 90; });
  ::testing::internal::CaptureStderr();
  const core::Dataset d = readSevenScenes(tmp.path().string());
  const std::string note = ::testing::internal::GetCapturedStderr();
  const core::PinholeIntrinsics& k = d.sensors[0].info().intrinsics;
  EXPECT_EQ(k.fx, 585);
  EXPECT_EQ(k.fy, 585);
  EXPECT_EQ(k.cx, 320);
  EXPECT_EQ(k.cy, 240);
  // The assumption is said, once, with the images' own size (these are not 640×480).
  EXPECT_NE(note.find("assuming the 7-Scenes Kinect intrinsics fx = fy = 585, cx = 320, cy = 240"), std::string::npos)
      << note;
  EXPECT_NE(note.find(std::to_string(kW) + "x" + std::to_string(kH)), std::string::npos) << note;
  const core::Frame f = d.sensors[0].load(0);
  ASSERT_EQ(f.color.width(), kW);
  ASSERT_EQ(f.color.height(), kH);
  EXPECT_NEAR(f.color(10, 10, 0), 90, 3);
  EXPECT_NEAR(f.intensity(10, 10), 90, 3);
}

TEST(SevenScenes, RejectsMissingDirectoryAndEmptyDataset) {
  test::TempDir tmp;
  expectThrowContaining<core::IoError>([&] { readSevenScenes((tmp / "absent").string()); },
                                       {"absent", "directory not found"});
  fs::create_directory(tmp / "rgbd-frames");
  expectThrowContaining<core::IoError>([&] { readSevenScenes(tmp.path().string()); },
                                       {"no frames found in " + tmp.path().string()});
}

TEST(SevenScenes, MissingPoseFileIsNamed) {
  test::TempDir tmp;
  writeSequence(tmp.path(), "", {0, 1}, true);
  fs::remove(tmp / "frame-000001.pose.txt");
  expectThrowContaining<core::IoError>(
      [&] { readSevenScenes(tmp.path().string()); },
      {(tmp / "frame-000001.pose.txt").string(), "file not found"});
}

TEST(SevenScenes, NonRigidPoseNamesTheFile) {
  test::TempDir tmp;
  writeSequence(tmp.path(), "", {0, 1}, true);
  Eigen::Matrix4d scaled = fixturePose(1);
  scaled.topLeftCorner<3, 3>() *= 1.2;
  writeText(tmp / "frame-000001.pose.txt", matrixText(scaled));
  expectThrowContaining<std::invalid_argument>(
      [&] { readSevenScenes(tmp.path().string()); },
      {(tmp / "frame-000001.pose.txt").string(), "not a rigid transform", "orthonormal"});
}

TEST(SevenScenes, GarbledPoseAndIntrinsicsNameFileAndLine) {
  test::TempDir tmp;
  writeSequence(tmp.path(), "", {0}, true);
  writeText(tmp / "frame-000000.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 x1 0\n0 0 0 1\n");
  expectThrowContaining<core::IoError>([&] { readSevenScenes(tmp.path().string()); },
                                       {"frame-000000.pose.txt", "line 3", "'x1' is not a number"});
  writeText(tmp / "frame-000000.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  expectThrowContaining<core::IoError>([&] { readSevenScenes(tmp.path().string()); },
                                       {"frame-000000.pose.txt", "4x4", "found 12 numbers"});
  writeText(tmp / "frame-000000.pose.txt", matrixText(fixturePose(0)));
  writeText(tmp / "camera-intrinsics.txt", "500 0 30\n0 500 20\n");
  expectThrowContaining<core::IoError>([&] { readSevenScenes(tmp.path().string()); },
                                       {"camera-intrinsics.txt", "3x3"});
  writeText(tmp / "camera-intrinsics.txt", "-500 0 30\n0 500 20\n0 0 1\n");
  expectThrowContaining<std::invalid_argument>([&] { readSevenScenes(tmp.path().string()); },
                                               {"camera-intrinsics.txt", "focal"});
}

TEST(SevenScenes, BadDepthImagesFailOnLoadNamingTheFile) {
  test::TempDir tmp;
  writeSequence(tmp.path(), "", {0, 1, 2}, true);
  writeU16Png(tmp / "frame-000001.depth.png", kW / 2, kH / 2, [](int, int) { return 1000; });
  writeU8Image(tmp / "frame-000002.depth.png", kW, kH, 1, [](int, int, int) { return 10; });
  const core::Dataset d = readSevenScenes(tmp.path().string());
  EXPECT_NO_THROW(d.sensors[0].load(0));
  expectThrowContaining<core::IoError>(
      [&] { d.sensors[0].load(1); }, {"frame-000001.depth.png", "image is 32x24, expected 64x48"});
  expectThrowContaining<core::IoError>(
      [&] { d.sensors[0].load(2); },
      {"frame-000002.depth.png", "expected 16-bit single-channel PNG, got 8-bit single-channel"});
}

/// Parses a pose file independently of the reader, for the real-data check.
Eigen::Matrix4d parsePoseIndependently(const fs::path& path) {
  std::ifstream in(path);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  return m;
}

TEST(SevenScenesRealData, Loads50FramesOfTheSharedSequence) {
  SEMFUSE_REQUIRE_DATA("7scenes-50");
  const fs::path dir = test::sharedData("7scenes-50");
  EXPECT_EQ(detectDatasetFormat(dir.string()), DatasetFormat::kSevenScenes);
  const core::Dataset d = openDataset(dir.string());
  ASSERT_EQ(d.sensors.size(), 1u);
  const core::SensorStream& s = d.sensors[0];
  ASSERT_EQ(s.size(), 50u);
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_EQ(k.fx, 585);
  EXPECT_EQ(k.fy, 585);
  EXPECT_EQ(k.cx, 320);
  EXPECT_EQ(k.cy, 240);
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  // The file's rotations are orthonormal only to ~1.5e-4 (8 printed digits of a drifting
  // estimate); core::RigidTransform::fromMatrix re-orthonormalises them, which moves entries by
  // up to ~6e-5. Translations are kept exactly.
  for (auto [i, name] : {std::pair<size_t, const char*>{0, "frame-000150.pose.txt"},
                         std::pair<size_t, const char*>{49, "frame-000199.pose.txt"}}) {
    const Eigen::Matrix4d file = parsePoseIndependently(dir / "rgbd-frames" / name);
    EXPECT_EQ(s.pose(i).translation(), Eigen::Vector3d(file.topRightCorner<3, 1>())) << name;
    EXPECT_LT((s.pose(i).rotation() - file.topLeftCorner<3, 3>()).cwiseAbs().maxCoeff(), 2e-4)
        << name;
  }
  EXPECT_DOUBLE_EQ(s.timestamp(0), 150 / 30.0);
  for (size_t i : {size_t(0), size_t(25), size_t(49)}) {
    const core::Frame f = s.load(i);
    float lo = 1e9f, hi = 0;
    size_t valid = 0;
    for (float z : f.depth_m.storage()) {
      if (z <= 0) continue;
      ++valid;
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
    EXPECT_GT(valid, f.depth_m.size() / 2) << i;
    EXPECT_GE(lo, 0.5f) << i;
    EXPECT_LE(hi, 4.0f) << i;
    EXPECT_EQ(f.color.width(), 640);
    EXPECT_EQ(f.intensity.height(), 480);
  }
}

}  // namespace
}  // namespace semfuse::io
