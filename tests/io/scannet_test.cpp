#include "io/scannet.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "common/test_data.h"
#include "core/error.h"
#include "io/dataset_reader.h"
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

constexpr int kW = 32, kH = 24;            // depth
constexpr int kColorW = 48, kColorH = 36;  // colour, as ScanNet's 1296×968 vs 640×480
constexpr double kInf = std::numeric_limits<double>::infinity();

uint16_t depthMm(int frame, int u, int v) {
  return (u + v) % 7 == 0 ? 0 : static_cast<uint16_t>(800 + 50 * frame + u + kW * v);
}

Eigen::Matrix4d framePose(int n) {
  return makePose(0.3 + 0.05 * n, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(n, 0.5, 1.5));
}

Eigen::Matrix4d depthIntrinsics4() {
  Eigen::Matrix4d K = Eigen::Matrix4d::Identity();
  K(0, 0) = 288.5;
  K(1, 1) = 289.25;
  K(0, 2) = 15.5;
  K(1, 2) = 11.75;
  return K;
}

// ---------------------------------------------------------------------------------------------
// Exported folders

/// Frames 0, 1, 2, 10; frame 1 has lost tracking (-inf pose).
fs::path writeExport(const fs::path& parent) {
  const fs::path dir = parent / "scene0000_00";
  for (int n : {0, 1, 2, 10}) {
    const std::string s = std::to_string(n);
    writeU16Png(dir / "depth" / (s + ".png"), kW, kH,
                [n](int u, int v) { return depthMm(n, u, v); });
    // Left half dark, right half bright, to check the nearest-neighbour resize.
    writeU8Image(dir / "color" / (s + ".jpg"), kColorW, kColorH, 3,
                 [](int u, int, int) { return u < kColorW / 2 ? 20 : 220; });
    Eigen::Matrix4d pose = framePose(n);
    if (n == 1) pose.setConstant(-kInf);
    writeText(dir / "pose" / (s + ".txt"), matrixText(pose, " ", "\n"));
  }
  writeText(dir / "intrinsic" / "intrinsic_depth.txt", matrixText(depthIntrinsics4(), " ", "\n"));
  writeText(dir / "intrinsic" / "intrinsic_color.txt",
            matrixText(Eigen::Matrix4d::Identity(), " ", "\n"));
  return dir;
}

TEST(ScanNetExport, SkipsLostTrackingAndReadsDepthPosesIntrinsicsColour) {
  test::TempDir tmp;
  const fs::path dir = writeExport(tmp.path());
  EXPECT_EQ(detectDatasetFormat(dir.string()), DatasetFormat::kScanNet);
  const core::Dataset d = openDataset(dir.string());
  EXPECT_EQ(d.name, "scene0000_00");
  EXPECT_EQ(d.labels.classes, std::vector<std::string>{"occupied"});
  const core::SensorStream& s = d.sensors.at(0);
  EXPECT_EQ(s.info().model, "real");
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_EQ(k.fx, 288.5);
  EXPECT_EQ(k.fy, 289.25);
  EXPECT_EQ(k.cx, 15.5);
  EXPECT_EQ(k.cy, 11.75);
  EXPECT_EQ(k.width, kW);
  EXPECT_EQ(k.height, kH);
  ASSERT_EQ(s.size(), 3u);
  const int numbers[] = {0, 2, 10};
  for (size_t i = 0; i < 3; ++i) {
    const int n = numbers[i];
    EXPECT_DOUBLE_EQ(s.timestamp(i), n / 30.0);
    EXPECT_TRUE(s.pose(i).matrix().isApprox(framePose(n), 1e-12)) << i;
    const core::Frame f = s.load(i);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        ASSERT_EQ(f.depth_m(u, v), static_cast<float>(depthMm(n, u, v) / 1000.0));
    ASSERT_EQ(f.color.width(), kW);
    ASSERT_EQ(f.color.height(), kH);
    EXPECT_NEAR(f.intensity(2, 10), 20, 4);
    EXPECT_NEAR(f.intensity(kW - 3, 10), 220, 4);
  }
}

TEST(ScanNetExport, RejectsMissingAndBadFiles) {
  test::TempDir tmp;
  const fs::path dir = writeExport(tmp.path());
  Eigen::Matrix4d scaled = framePose(2);
  scaled.topLeftCorner<3, 3>() *= 2;
  writeText(dir / "pose" / "2.txt", matrixText(scaled, " ", "\n"));
  expectThrowContaining<std::invalid_argument>([&] { readScanNetExport(dir.string()); },
                                               {(dir / "pose" / "2.txt").string(), "rigid"});
  fs::remove(dir / "pose" / "2.txt");
  expectThrowContaining<core::IoError>([&] { readScanNetExport(dir.string()); },
                                       {(dir / "pose" / "2.txt").string(), "file not found"});
  fs::remove(dir / "intrinsic" / "intrinsic_depth.txt");
  expectThrowContaining<core::IoError>([&] { readScanNetExport(dir.string()); },
                                       {"intrinsic_depth.txt", "file not found"});
  fs::remove_all(dir / "pose");
  expectThrowContaining<core::IoError>([&] { readScanNetExport(dir.string()); },
                                       {"pose", "directory not found"});
}

TEST(ScanNetExport, AllPosesLostIsAnEmptyDataset) {
  test::TempDir tmp;
  const fs::path dir = writeExport(tmp.path());
  for (int n : {0, 2, 10})
    writeText(dir / "pose" / (std::to_string(n) + ".txt"),
              matrixText(Eigen::Matrix4d::Constant(-kInf), " ", "\n"));
  expectThrowContaining<core::IoError>([&] { readScanNetExport(dir.string()); },
                                       {"no frames found in", "-inf"});
  fs::remove_all(dir / "depth");
  fs::create_directory(dir / "depth");
  expectThrowContaining<core::IoError>([&] { readScanNetExport(dir.string()); },
                                       {"no frames found in"});
}

// ---------------------------------------------------------------------------------------------
// .sens files, written here byte by byte following ScanNet's sensorData.h (version 4)

struct SensOptions {
  uint32_t version = 4;
  int32_t color_compression = 2;  // JPEG
  int32_t depth_compression = 1;  // zlib_ushort
  float depth_shift = 1000;
  std::vector<uint64_t> timestamps_us = {1000000, 1033333, 1066666};
  bool corrupt_zlib = false;
};

class ByteWriter {
 public:
  template <typename T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void putBytes(const std::vector<uint8_t>& b) { bytes.insert(bytes.end(), b.begin(), b.end()); }
  void putMatrix(const Eigen::Matrix4d& m) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) put(static_cast<float>(m(r, c)));
  }
  std::vector<uint8_t> bytes;
};

/// Depth frame n as uint16 millimetres (row-major).
std::vector<uint16_t> sensDepth(int n) {
  std::vector<uint16_t> d(kW * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) d[v * kW + u] = depthMm(n, u, v);
  return d;
}

/// Three frames; frame 1 has a -inf pose (lost tracking).
std::vector<uint8_t> makeSens(const SensOptions& o) {
  ByteWriter w;
  w.put(o.version);
  const std::string name = "StructureSensor";
  w.put(static_cast<uint64_t>(name.size()));
  w.putBytes(std::vector<uint8_t>(name.begin(), name.end()));
  Eigen::Matrix4d K_color = Eigen::Matrix4d::Identity();
  K_color(0, 0) = K_color(1, 1) = 400;
  w.putMatrix(K_color);
  w.putMatrix(Eigen::Matrix4d::Identity());
  w.putMatrix(depthIntrinsics4());
  w.putMatrix(Eigen::Matrix4d::Identity());
  w.put(o.color_compression);
  w.put(o.depth_compression);
  w.put(static_cast<uint32_t>(kColorW));
  w.put(static_cast<uint32_t>(kColorH));
  w.put(static_cast<uint32_t>(kW));
  w.put(static_cast<uint32_t>(kH));
  w.put(o.depth_shift);
  w.put(static_cast<uint64_t>(3));
  for (int n = 0; n < 3; ++n) {
    Eigen::Matrix4d pose = framePose(n);
    if (n == 1) pose.setConstant(-kInf);
    w.putMatrix(pose);
    w.put(o.timestamps_us[n]);
    w.put(o.timestamps_us[n]);
    cv::Mat bgr(kColorH, kColorW, CV_8UC3, cv::Scalar(30, 60, 200 + n));
    std::vector<uint8_t> color;
    EXPECT_TRUE(cv::imencode(".jpg", bgr, color));
    const std::vector<uint16_t> depth = sensDepth(n);
    std::vector<uint8_t> depth_bytes(depth.size() * 2);
    std::memcpy(depth_bytes.data(), depth.data(), depth_bytes.size());
    if (o.depth_compression == 1) {
      uLongf len = compressBound(depth_bytes.size());
      std::vector<uint8_t> z(len);
      EXPECT_EQ(compress(z.data(), &len, depth_bytes.data(), depth_bytes.size()), Z_OK);
      z.resize(len);
      if (o.corrupt_zlib) z[len / 2] ^= 0xFF, z[2] ^= 0x55;
      depth_bytes = z;
    }
    w.put(static_cast<uint64_t>(color.size()));
    w.put(static_cast<uint64_t>(depth_bytes.size()));
    w.putBytes(color);
    w.putBytes(depth_bytes);
  }
  // sensorData.h appends IMU frames after the RGB-D frames; readers must tolerate trailing data.
  w.put(static_cast<uint64_t>(0));
  return w.bytes;
}

fs::path writeSens(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  EXPECT_TRUE(out.good());
  return path;
}

void expectSensFramesRoundTrip(const core::Dataset& d) {
  const core::SensorStream& s = d.sensors.at(0);
  const core::PinholeIntrinsics& k = s.info().intrinsics;
  EXPECT_EQ(k.fx, 288.5);
  EXPECT_EQ(k.fy, 289.25);
  EXPECT_EQ(k.cx, 15.5);
  EXPECT_EQ(k.cy, 11.75);
  EXPECT_EQ(k.width, kW);
  EXPECT_EQ(k.height, kH);
  ASSERT_EQ(s.size(), 2u);  // frame 1 skipped
  const int numbers[] = {0, 2};
  for (size_t i = 0; i < 2; ++i) {
    const int n = numbers[i];
    // Poses are stored as float32: equal up to float rounding.
    EXPECT_TRUE(s.pose(i).matrix().isApprox(framePose(n), 1e-6)) << i;
    const core::Frame f = s.load(i);
    const std::vector<uint16_t> depth = sensDepth(n);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        ASSERT_EQ(f.depth_m(u, v), static_cast<float>(depth[v * kW + u] / 1000.0));
    ASSERT_EQ(f.color.width(), kW);
    EXPECT_NEAR(f.color(5, 5, 0), 200 + n, 3);  // red (BGR 2 in the JPEG)
    EXPECT_NEAR(f.color(5, 5, 1), 60, 3);
    EXPECT_NEAR(f.color(5, 5, 2), 30, 3);
    EXPECT_EQ(f.intensity.width(), kW);
  }
}

TEST(ScanNetSens, ReadsZlibDepthJpegColourSkipsLostTracking) {
  test::TempDir tmp;
  const fs::path path = writeSens(tmp / "scene0001_00.sens", makeSens({}));
  EXPECT_EQ(detectDatasetFormat(path.string()), DatasetFormat::kScanNet);
  const core::Dataset d = openDataset(path.string());
  EXPECT_EQ(d.name, "scene0001_00");
  EXPECT_EQ(d.labels.classes, std::vector<std::string>{"occupied"});
  expectSensFramesRoundTrip(d);
  EXPECT_DOUBLE_EQ(d.sensors[0].timestamp(0), 1.0);
  EXPECT_DOUBLE_EQ(d.sensors[0].timestamp(1), 1.066666);
}

TEST(ScanNetSens, ReadsRawDepthAndDepthShift) {
  test::TempDir tmp;
  SensOptions o;
  o.depth_compression = 0;
  o.timestamps_us = {0, 0, 0};  // no timestamps: frame index at 30 Hz
  const core::Dataset d = readScanNetSens(writeSens(tmp / "raw.sens", makeSens(o)).string());
  expectSensFramesRoundTrip(d);
  EXPECT_DOUBLE_EQ(d.sensors[0].timestamp(1), 2 / 30.0);
  o.depth_shift = 5000;
  const core::Dataset d5 = readScanNetSens(writeSens(tmp / "raw5.sens", makeSens(o)).string());
  EXPECT_EQ(d5.sensors[0].load(0).depth_m(1, 0), static_cast<float>(depthMm(0, 1, 0) / 5000.0));
}

TEST(ScanNetSens, RejectsOcciUnknownVersionAndTruncation) {
  test::TempDir tmp;
  SensOptions occi;
  occi.depth_compression = 2;
  const fs::path p_occi = writeSens(tmp / "occi.sens", makeSens(occi));
  expectThrowContaining<core::IoError>([&] { readScanNetSens(p_occi.string()); },
                                       {p_occi.string(), "occi", "not supported"});
  SensOptions v3;
  v3.version = 3;
  const fs::path p_v3 = writeSens(tmp / "v3.sens", makeSens(v3));
  expectThrowContaining<core::IoError>([&] { readScanNetSens(p_v3.string()); },
                                       {p_v3.string(), "unsupported .sens version 3"});

  const std::vector<uint8_t> full = makeSens({});
  for (size_t keep : {size_t(2), size_t(30), size_t(200), full.size() / 2, full.size() - 20}) {
    const fs::path p =
        writeSens(tmp / "cut.sens", std::vector<uint8_t>(full.begin(), full.begin() + keep));
    expectThrowContaining<core::IoError>([&] { readScanNetSens(p.string()); },
                                         {p.string(), "truncated .sens file"});
  }
  expectThrowContaining<core::IoError>([&] { readScanNetSens((tmp / "none.sens").string()); },
                                       {"none.sens", "file not found"});
}

TEST(ScanNetSens, CorruptDepthFailsOnLoadNamingTheFile) {
  test::TempDir tmp;
  SensOptions o;
  o.corrupt_zlib = true;
  const fs::path p = writeSens(tmp / "bad.sens", makeSens(o));
  const core::Dataset d = readScanNetSens(p.string());
  EXPECT_THROW(d.sensors[0].load(0), core::IoError);
  try {
    d.sensors[0].load(0);
  } catch (const core::IoError& e) {
    EXPECT_EQ(e.path(), p.string());
    EXPECT_NE(std::string(e.what()).find("frame 0"), std::string::npos) << e.what();
  }
}

TEST(ScanNetSens, GarbledHeaderDoesNotAllocateOrCrash) {
  test::TempDir tmp;
  std::vector<uint8_t> bytes = makeSens({});
  // Sensor-name length of 2^60.
  const uint64_t huge = uint64_t(1) << 60;
  std::memcpy(bytes.data() + 4, &huge, sizeof(huge));
  const fs::path p = writeSens(tmp / "garbled.sens", bytes);
  expectThrowContaining<core::IoError>([&] { readScanNetSens(p.string()); },
                                       {p.string(), "garbled header"});
}

}  // namespace
}  // namespace semfuse::io
