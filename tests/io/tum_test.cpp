#include "io/tum.h"

#include <gtest/gtest.h>

#include "common/test_data.h"
#include "core/error.h"
#include "io/dataset_reader.h"
#include "io_fixtures.h"

namespace semfuse::io {
namespace {

namespace fs = std::filesystem;
using testing::expectThrowContaining;
using testing::writeText;
using testing::writeU16Png;
using testing::writeU8Image;

constexpr int kW = 40, kH = 30;

uint16_t fixtureDepth(int frame, int u, int v) {
  return u == 0 ? 0 : static_cast<uint16_t>(5000 + 1000 * frame + u + kW * v);
}

/// A TUM sequence: four depth frames at 1.000, 1.033, 1.066, 1.100 s. Ground truth lies within
/// 0.02 s of frames 0, 1 and 3 (frame 2 has none and is skipped); colour lies within 0.02 s of
/// frames 0 and 3 only.
fs::path writeSequence(const fs::path& parent, const std::string& name) {
  const fs::path dir = parent / name;
  const char* depth_ts[] = {"1.000000", "1.033000", "1.066000", "1.100000"};
  std::string depth_txt = "# depth maps\n# file: 'test.bag'\n# timestamp filename\n";
  for (int i = 0; i < 4; ++i) {
    const std::string file = std::string("depth/") + depth_ts[i] + ".png";
    depth_txt += std::string(depth_ts[i]) + " " + file + "\n";
    writeU16Png(dir / file, kW, kH, [i](int u, int v) { return fixtureDepth(i, u, v); });
  }
  writeText(dir / "depth.txt", depth_txt);
  writeText(dir / "rgb.txt",
            "# color images\n# timestamp filename\n"
            "1.010000 rgb/1.010000.png\n1.060000 rgb/1.060000.png\n1.101000 rgb/1.101000.png\n");
  for (const char* t : {"1.010000", "1.060000", "1.101000"})
    writeU8Image(dir / "rgb" / (std::string(t) + ".png"), kW, kH, 3,
                 [](int u, int v, int c) { return (10 * c + u + v) % 256; });
  // Unnormalised-looking but unit quaternions; the 1.1150 entry is farther from frame 3 than
  // 1.0950 and must not be chosen.
  writeText(dir / "groundtruth.txt",
            "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n"
            "0.9950 1.0 2.0 3.0 0 0 0 1\n"
            "1.0400 1.1 2.1 3.1 0.5 0.5 0.5 0.5\n"
            "1.0950 -1 0.25 4 0 0.6 0 0.8\n"
            "1.1150 9 9 9 0 0 0 1\n");
  return dir;
}

TEST(Tum, AssociatesNearestTimestampsAndConvertsDepthPosesAndIntrinsics) {
  test::TempDir tmp;
  const fs::path dir = writeSequence(tmp.path(), "rgbd_dataset_freiburg1_desk");
  EXPECT_EQ(detectDatasetFormat(dir.string()), DatasetFormat::kTum);
  const core::Dataset d = readTum(dir.string());
  EXPECT_EQ(d.name, "rgbd_dataset_freiburg1_desk");
  EXPECT_EQ(d.labels.classes, std::vector<std::string>{"occupied"});
  const core::SensorStream& s = d.sensors.at(0);
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_EQ(k.fx, 517.3);
  EXPECT_EQ(k.fy, 516.5);
  EXPECT_EQ(k.cx, 318.6);
  EXPECT_EQ(k.cy, 255.3);
  EXPECT_EQ(k.width, kW);
  EXPECT_EQ(k.height, kH);
  ASSERT_EQ(s.size(), 3u);  // frame 2 (1.066 s) has no pose within 0.02 s
  EXPECT_EQ(s.timestamp(0), 1.0);
  EXPECT_EQ(s.timestamp(1), 1.033);
  EXPECT_EQ(s.timestamp(2), 1.1);

  EXPECT_TRUE(s.pose(0).matrix().isApprox(
      [] {
        Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
        m.topRightCorner<3, 1>() = Eigen::Vector3d(1, 2, 3);
        return m;
      }(),
      1e-12));
  const Eigen::Matrix3d R1 = Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5).toRotationMatrix();
  EXPECT_TRUE(s.pose(1).rotation().isApprox(R1, 1e-12));
  EXPECT_TRUE(s.pose(1).translation().isApprox(Eigen::Vector3d(1.1, 2.1, 3.1), 1e-12));
  const Eigen::Matrix3d R2 = Eigen::Quaterniond(0.8, 0, 0.6, 0).toRotationMatrix();
  EXPECT_TRUE(s.pose(2).rotation().isApprox(R2, 1e-12));
  EXPECT_TRUE(s.pose(2).translation().isApprox(Eigen::Vector3d(-1, 0.25, 4), 1e-12));

  const int source_frame[] = {0, 1, 3};
  for (size_t i = 0; i < 3; ++i) {
    const core::Frame f = s.load(i);
    EXPECT_EQ(f.depth_m(0, 5), 0.f);
    for (int v = 0; v < kH; v += 3)
      for (int u = 1; u < kW; u += 4)
        ASSERT_EQ(f.depth_m(u, v),
                  static_cast<float>(fixtureDepth(source_frame[i], u, v) / 5000.0));
    // Colour within 0.02 s for frames 0 (1.010) and 3 (1.101), none for frame 1.
    EXPECT_EQ(f.color.empty(), i == 1) << i;
    if (!f.color.empty()) {
      EXPECT_EQ(f.color(3, 2, 2), 3 + 2);  // blue = file channel 0
      EXPECT_EQ(f.intensity.width(), kW);
    }
  }
}

TEST(Tum, IntrinsicsFromFolderNameOrCameraTxt) {
  test::TempDir tmp;
  auto intrinsics = [](const fs::path& dir) {
    return readTum(dir.string()).sensors[0].info().intrinsics;
  };
  const auto k2 = intrinsics(writeSequence(tmp.path(), "rgbd_dataset_freiburg2_xyz"));
  EXPECT_EQ(k2.fx, 520.9);
  EXPECT_EQ(k2.cy, 249.7);
  const auto k3 = intrinsics(writeSequence(tmp.path(), "rgbd_dataset_freiburg3_office"));
  EXPECT_EQ(k3.fx, 535.4);
  EXPECT_EQ(k3.fy, 539.2);
  EXPECT_EQ(k3.cx, 320.1);
  EXPECT_EQ(k3.cy, 247.6);
  const fs::path other = writeSequence(tmp.path(), "my_sequence");
  const auto k0 = intrinsics(other);
  EXPECT_EQ(k0.fx, 525);
  EXPECT_EQ(k0.fy, 525);
  EXPECT_EQ(k0.cx, 319.5);
  EXPECT_EQ(k0.cy, 239.5);
  writeText(other / "camera.txt", "# fx fy cx cy\n600.5 601.25 20 15\n");
  const auto kc = intrinsics(other);
  EXPECT_EQ(kc.fx, 600.5);
  EXPECT_EQ(kc.fy, 601.25);
  EXPECT_EQ(kc.cx, 20);
  EXPECT_EQ(kc.cy, 15);
  writeText(other / "camera.txt", "600.5 601.25 20\n");
  expectThrowContaining<core::IoError>([&] { readTum(other.string()); },
                                       {"camera.txt", "line 1", "'fx fy cx cy'"});
}

TEST(Tum, RejectsGarbledListsNamingFileAndLine) {
  test::TempDir tmp;
  const fs::path dir = writeSequence(tmp.path(), "seq");
  writeText(dir / "groundtruth.txt", "# header\n1.0 1 2 3 0 0 0\n");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"groundtruth.txt", "line 2", "found 7 fields"});
  writeText(dir / "groundtruth.txt", "1.0 1 2 3 0 0 0 abc\n");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"groundtruth.txt", "line 1", "'abc' is not a number"});
  writeText(dir / "groundtruth.txt", "1.0 1 2 3 0 0 0 2\n");
  expectThrowContaining<std::invalid_argument>([&] { readTum(dir.string()); },
                                               {"groundtruth.txt line 1", "unit quaternion"});
  writeText(dir / "groundtruth.txt", "1.0 1 2 3 0 0 0 1\n");
  writeText(dir / "depth.txt", "1.000000\n");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"depth.txt", "line 1", "'timestamp filename'"});
}

TEST(Tum, RejectsMissingFilesAndDatasetsWithoutAssociations) {
  test::TempDir tmp;
  const fs::path dir = writeSequence(tmp.path(), "seq");
  fs::remove(dir / "depth" / "1.000000.png");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"1.000000.png", "file not found"});
  writeText(dir / "groundtruth.txt", "50.0 1 2 3 0 0 0 1\n");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"no frames found in", "within 0.02 s"});
  fs::remove(dir / "groundtruth.txt");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"groundtruth.txt", "file not found"});
  writeText(dir / "groundtruth.txt", "");
  writeText(dir / "depth.txt", "# nothing\n");
  expectThrowContaining<core::IoError>([&] { readTum(dir.string()); },
                                       {"no frames found in", "depth.txt lists no images"});
}

TEST(Tum, ColourIsOptional) {
  test::TempDir tmp;
  const fs::path dir = writeSequence(tmp.path(), "seq");
  fs::remove(dir / "rgb.txt");
  const core::Dataset d = readTum(dir.string());
  ASSERT_EQ(d.sensors[0].size(), 3u);
  EXPECT_TRUE(d.sensors[0].load(0).color.empty());
}

}  // namespace
}  // namespace semfuse::io
