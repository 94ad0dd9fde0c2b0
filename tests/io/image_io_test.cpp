#include "io/image_io.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>
#include <limits>

#include "common/test_data.h"
#include "core/error.h"
#include "core/frame.h"
#include "io/internal/cv_image.h"
#include "io_fixtures.h"

namespace semfuse::io {
namespace {

using testing::expectThrowContaining;
using testing::writeText;
using testing::writeU16Png;
using testing::writeU8Image;

TEST(ReadDepthPng, ConvertsMillimetresAndMarksInvalidValues) {
  test::TempDir tmp;
  const auto path = tmp / "d.png";
  const uint16_t values[] = {0, 1000, 1234, 65535, 5000, 1};
  writeU16Png(path, 3, 2, [&](int u, int v) { return values[v * 3 + u]; });
  const core::DepthImage d = readDepthPng(path.string(), 1000, 3, 2);
  ASSERT_EQ(d.width(), 3);
  ASSERT_EQ(d.height(), 2);
  EXPECT_EQ(d(0, 0), 0.f);
  EXPECT_EQ(d(1, 0), 1.f);
  EXPECT_EQ(d(2, 0), static_cast<float>(1234 / 1000.0));
  EXPECT_EQ(d(0, 1), 0.f);  // 65535 is invalid, not 65.5 m
  EXPECT_EQ(d(1, 1), 5.f);
  EXPECT_EQ(d(2, 1), static_cast<float>(0.001));
  // TUM scale.
  EXPECT_EQ(readDepthPng(path.string(), 5000)(1, 1), 1.f);
}

TEST(ReadDepthPng, NeverReturnsNonFiniteOrNegativeDepth) {
  test::TempDir tmp;
  const auto path = tmp / "d.png";
  writeU16Png(path, 256, 256, [](int u, int v) { return static_cast<uint16_t>(v * 256 + u); });
  const core::DepthImage d = readDepthPng(path.string(), 1000);
  for (float x : d.storage()) ASSERT_TRUE(std::isfinite(x) && x >= 0) << x;
  core::Frame f;
  f.depth_m = d;
  EXPECT_NO_THROW(core::validateFrame(f, 256, 256, "test"));
}

TEST(ReadDepthPng, MissingFileNamesThePath) {
  test::TempDir tmp;
  const std::string path = (tmp / "nope.png").string();
  expectThrowContaining<core::IoError>([&] { readDepthPng(path, 1000); }, {path, "not found"});
}

TEST(ReadDepthPng, RejectsEightBitColourPng) {
  test::TempDir tmp;
  const auto path = tmp / "rgb.png";
  writeU8Image(path, 4, 4, 3, [](int, int, int) { return 7; });
  expectThrowContaining<core::IoError>(
      [&] { readDepthPng(path.string(), 1000); },
      {path.string(), "expected 16-bit single-channel PNG, got 8-bit 3-channel"});
  writeU8Image(path, 4, 4, 1, [](int, int, int) { return 7; });
  expectThrowContaining<core::IoError>(
      [&] { readDepthPng(path.string(), 1000); },
      {"expected 16-bit single-channel PNG, got 8-bit single-channel"});
}

TEST(ReadDepthPng, RejectsWrongSize) {
  test::TempDir tmp;
  const auto path = tmp / "small.png";
  writeU16Png(path, 320, 240, [](int, int) { return 1000; });
  expectThrowContaining<core::IoError>([&] { readDepthPng(path.string(), 1000, 640, 480); },
                                       {path.string(), "image is 320x240, expected 640x480"});
}

TEST(ReadDepthPng, RejectsGarbageAndBadScale) {
  test::TempDir tmp;
  const auto path = tmp / "garbage.png";
  writeText(path, "this is not a PNG");
  expectThrowContaining<core::IoError>([&] { readDepthPng(path.string(), 1000); },
                                       {path.string(), "cannot decode image"});
  writeText(tmp / "empty.png", "");
  EXPECT_THROW(readDepthPng((tmp / "empty.png").string(), 1000), core::IoError);
  EXPECT_THROW(readDepthPng((tmp / "dir.png").string(), 0), std::invalid_argument);
  std::filesystem::create_directory(tmp / "dir.png");
  expectThrowContaining<core::IoError>([&] { readDepthPng((tmp / "dir.png").string(), 1000); },
                                       {"is a directory"});
}

// Pixels come back exactly as written, colour files keep their channels, and a damaged PNG
// (truncated, or a flipped byte that fails the chunk CRC) fails naming the file.
TEST(ReadDepthPng, GreyPngsDecodeExactlyAndDamagedOnesNameTheFile) {
  test::TempDir tmp;
  const auto path = tmp / "d.png";
  writeU16Png(path, 37, 23, [](int u, int v) { return static_cast<uint16_t>((u * 7919 + v * 104729) % 65536); });
  const cv::Mat ours = internal::readMat(path.string());
  ASSERT_EQ(ours.type(), CV_16UC1);
  ASSERT_EQ(ours.cols, 37);
  ASSERT_EQ(ours.rows, 23);
  for (int v = 0; v < 23; ++v)
    for (int u = 0; u < 37; ++u) ASSERT_EQ(ours.at<uint16_t>(v, u), (u * 7919 + v * 104729) % 65536) << u << "," << v;
  const cv::Mat rgb(5, 4, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::imwrite((tmp / "c.png").string(), rgb);
  EXPECT_EQ(internal::readMat((tmp / "c.png").string()).type(), CV_8UC3);

  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto damaged = tmp / "damaged.png";
  std::ofstream(damaged, std::ios::binary) << bytes.substr(0, bytes.size() / 2);  // truncated
  expectThrowContaining<core::IoError>([&] { readDepthPng(damaged.string(), 1000); },
                                       {damaged.string(), "cannot decode image"});
  std::string flipped = bytes;
  flipped[flipped.size() / 2] = char(flipped[flipped.size() / 2] ^ 0x55);  // inside IDAT: CRC fails
  std::ofstream(damaged, std::ios::binary | std::ios::trunc) << flipped;
  expectThrowContaining<core::IoError>([&] { readDepthPng(damaged.string(), 1000); },
                                       {damaged.string(), "cannot decode image"});
}

TEST(WriteDepthPng, RoundTripsQuantisedDepthAndSanitisesInvalidValues) {
  test::TempDir tmp;
  const std::string path = (tmp / "d.png").string();
  core::DepthImage d(4, 2);
  d(0, 0) = static_cast<float>(6250 / 5000.0);  // 1.25 m
  d(1, 0) = static_cast<float>(12345 / 5000.0);
  d(2, 0) = 0;
  d(3, 0) = 20.f;  // beyond 65534 / 5000 = 13.1068 m: saturates
  d(0, 1) = -1.f;
  d(1, 1) = std::numeric_limits<float>::quiet_NaN();
  d(2, 1) = std::numeric_limits<float>::infinity();
  d(3, 1) = static_cast<float>(1 / 5000.0);
  writeDepthPng(path, d, 5000);
  const core::DepthImage r = readDepthPng(path, 5000, 4, 2);
  EXPECT_EQ(r(0, 0), d(0, 0));
  EXPECT_EQ(r(1, 0), d(1, 0));
  EXPECT_EQ(r(2, 0), 0.f);
  EXPECT_EQ(r(3, 0), static_cast<float>(65534 / 5000.0));
  EXPECT_EQ(r(0, 1), 0.f);
  EXPECT_EQ(r(1, 1), 0.f);
  EXPECT_EQ(r(2, 1), 0.f);
  EXPECT_EQ(r(3, 1), d(3, 1));
  // The file itself is 16-bit single-channel.
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(m.type(), CV_16UC1);
  EXPECT_EQ(m.at<uint16_t>(0, 0), 6250);
  EXPECT_THROW(writeDepthPng(path, core::DepthImage(), 5000), std::invalid_argument);
  EXPECT_THROW(writeDepthPng(path, d, -1), std::invalid_argument);
}

TEST(ReadColorImage, ConvertsBgrFilesToRgb) {
  test::TempDir tmp;
  const auto path = tmp / "c.png";
  // OpenCV writes BGR: channel 0 is blue.
  writeU8Image(path, 5, 3, 3, [](int u, int v, int c) { return c == 0 ? 10 : c == 1 ? u : v; });
  const core::ColorImage rgb = readColorImage(path.string(), 5, 3);
  ASSERT_EQ(rgb.channels(), 3);
  EXPECT_EQ(rgb(4, 2, 0), 2);   // red = v
  EXPECT_EQ(rgb(4, 2, 1), 4);   // green = u
  EXPECT_EQ(rgb(4, 2, 2), 10);  // blue
  expectThrowContaining<core::IoError>([&] { readColorImage(path.string(), 6, 3); },
                                       {"image is 5x3, expected 6x3"});
}

TEST(ReadColorImage, AcceptsGreyAndJpegRejectsSixteenBit) {
  test::TempDir tmp;
  writeU8Image(tmp / "g.png", 2, 2, 1, [](int u, int v, int) { return 100 + u + 2 * v; });
  const core::ColorImage c = readColorImage((tmp / "g.png").string());
  EXPECT_EQ(c(1, 1, 0), 103);
  EXPECT_EQ(c(1, 1, 2), 103);
  writeU8Image(tmp / "c.jpg", 16, 16, 3, [](int, int, int) { return 128; });
  const core::ColorImage j = readColorImage((tmp / "c.jpg").string(), 16, 16);
  EXPECT_NEAR(j(8, 8, 1), 128, 2);
  writeU16Png(tmp / "d.png", 2, 2, [](int, int) { return 1; });
  expectThrowContaining<core::IoError>([&] { readColorImage((tmp / "d.png").string()); },
                                       {"expected 8-bit", "got 16-bit single-channel"});
}

TEST(ReadGrayImage, MatchesToGrayOfTheColourImage) {
  test::TempDir tmp;
  writeU8Image(tmp / "c.png", 7, 5, 3,
               [](int u, int v, int c) { return (u * 31 + v * 17 + c * 91) % 256; });
  const core::GrayImage g = readGrayImage((tmp / "c.png").string(), 7, 5);
  EXPECT_EQ(g.storage(), toGray(readColorImage((tmp / "c.png").string())).storage());
  writeU8Image(tmp / "g.png", 3, 1, 1, [](int u, int, int) { return 50 * u; });
  const core::GrayImage g1 = readGrayImage((tmp / "g.png").string());
  EXPECT_EQ(g1.channels(), 1);
  EXPECT_EQ(g1(2, 0), 100);
}

TEST(ReadLabelPng, MapsEightAndSixteenBitUnknownToNoLabel) {
  test::TempDir tmp;
  writeU8Image(tmp / "l8.png", 3, 1, 1, [](int u, int, int) { return u == 2 ? 255 : u; });
  const core::LabelImage l8 = readLabelPng((tmp / "l8.png").string(), 3, 1);
  EXPECT_EQ(l8(0, 0), 0);
  EXPECT_EQ(l8(1, 0), 1);
  EXPECT_EQ(l8(2, 0), core::kNoLabel);
  core::LabelImage labels(3, 2);
  labels(0, 0) = 11;
  labels(1, 0) = 300;
  labels(2, 1) = core::kNoLabel;
  writeLabelPng((tmp / "l16.png").string(), labels);
  EXPECT_EQ(readLabelPng((tmp / "l16.png").string(), 3, 2).storage(), labels.storage());
  writeU8Image(tmp / "rgb.png", 3, 1, 3, [](int, int, int) { return 1; });
  expectThrowContaining<core::IoError>([&] { readLabelPng((tmp / "rgb.png").string()); },
                                       {"single-channel label PNG, got 8-bit 3-channel"});
}

TEST(WritePng, RoundTripsGreyAndRgb) {
  test::TempDir tmp;
  core::ColorImage rgb(4, 3, 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb.data()[i] = static_cast<uint8_t>(i * 7);
  writePng((tmp / "rgb.png").string(), rgb);
  EXPECT_EQ(readColorImage((tmp / "rgb.png").string(), 4, 3).storage(), rgb.storage());
  core::GrayImage g(4, 3, 1);
  for (size_t i = 0; i < g.size(); ++i) g.data()[i] = static_cast<uint8_t>(255 - i);
  writePng((tmp / "g.png").string(), g);
  EXPECT_EQ(readGrayImage((tmp / "g.png").string(), 4, 3).storage(), g.storage());
  EXPECT_THROW(writePng((tmp / "x.png").string(), core::Image<uint8_t>(2, 2, 2)),
               std::invalid_argument);
  // Writes are atomic: no temporary is left beside the output.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path()))
    files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
}

TEST(ToGray, UsesBt601Luma) {
  core::ColorImage rgb(4, 1, 3);
  const uint8_t px[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
  for (int u = 0; u < 4; ++u)
    for (int c = 0; c < 3; ++c) rgb(u, 0, c) = px[u][c];
  const core::GrayImage g = toGray(rgb);
  EXPECT_EQ(g(0, 0), 76);   // 0.299 · 255 = 76.2
  EXPECT_EQ(g(1, 0), 150);  // 0.587 · 255 = 149.7
  EXPECT_EQ(g(2, 0), 29);   // 0.114 · 255 = 29.1
  EXPECT_EQ(g(3, 0), 255);
  EXPECT_THROW(toGray(core::ColorImage(2, 2, 1)), std::invalid_argument);
}

TEST(ResizeNearest, PicksThePixelUnderEachTargetCentre) {
  core::ColorImage rgb(4, 2, 3);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 4; ++u) rgb(u, v, 0) = static_cast<uint8_t>(10 * v + u);
  const core::ColorImage down = resizeNearest(rgb, 2, 1);
  EXPECT_EQ(down(0, 0, 0), 11);  // centre 0.5 -> source u = 1, v = 1
  EXPECT_EQ(down(1, 0, 0), 13);
  const core::ColorImage up = resizeNearest(rgb, 8, 4);
  EXPECT_EQ(up(0, 0, 0), 0);
  EXPECT_EQ(up(1, 0, 0), 0);
  EXPECT_EQ(up(2, 0, 0), 1);
  EXPECT_EQ(up(7, 3, 0), 13);
  EXPECT_EQ(resizeNearest(rgb, 4, 2).storage(), rgb.storage());
  EXPECT_THROW(resizeNearest(rgb, 0, 2), std::invalid_argument);
  EXPECT_THROW(resizeNearest(core::ColorImage(), 2, 2), std::invalid_argument);
}

TEST(DescribeMat, NamesBitDepthAndChannels) {
  EXPECT_EQ(internal::describeMat(cv::Mat(1, 1, CV_8UC3)), "8-bit 3-channel");
  EXPECT_EQ(internal::describeMat(cv::Mat(1, 1, CV_16UC1)), "16-bit single-channel");
  EXPECT_EQ(internal::describeMat(cv::Mat(1, 1, CV_32FC1)), "32-bit float single-channel");
}

}  // namespace
}  // namespace semfuse::io

namespace semfuse::io {
namespace {

TEST(FloatDepth, RoundTripsExactlyAndRejectsNonFinite) {
  test::TempDir tmp;
  core::DepthImage d(7, 5, 1, 0.f);
  for (int v = 0; v < 5; ++v)
    for (int u = 0; u < 7; ++u) d(u, v) = (u + 1) * 0.123456789f + v;
  d(3, 2) = 0.f;  // invalid stays 0
  const std::string path = (tmp / "d.tiff").string();
  writeDepthFloat(path, d);
  const core::DepthImage r = readDepthFloat(path, 7, 5);
  EXPECT_EQ(r.storage(), d.storage());
  EXPECT_THROW(readDepthFloat(path, 8, 5), core::IoError);
  d(1, 1) = -1.f;
  writeDepthFloat(path, d);
  try {
    readDepthFloat(path);
    FAIL() << "negative depth accepted";
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("negative at pixel (1, 1)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace semfuse::io
