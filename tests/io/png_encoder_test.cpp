// The PNG encoder against two decoders — OpenCV's (libpng) and the grey fast path — pixel for
// pixel, on every kind it writes, with each filter type it chooses from in use; and its refusals.
#include "io/internal/png_encoder.h"

#include "io/internal/grey_png.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <zlib.h>

#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::io::internal {
namespace {

/// Test pixels of each kind: noise, smooth ramps, flat runs and steps side by side, so that
/// different rows favour different filters.
template <typename T>
std::vector<T> testPixels(int width, int height, int channels, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<T> v(size_t(width) * height * channels);
  const double top = sizeof(T) == 1 ? 255 : 65535;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c) {
        double s;
        switch ((y / 3 + c) % 4) {
          case 0: s = std::uniform_real_distribution<double>(0, top)(rng); break;        // noise
          case 1: s = top * (x + 2 * y) / (width + 2 * height); break;                   // ramp
          case 2: s = x < width / 2 ? 17 : top - 3; break;                               // runs, a step
          default: s = top * 0.5 * (1 + std::sin(0.3 * x) * std::cos(0.2 * y)); break;  // smooth
        }
        v[(size_t(y) * width + x) * channels + c] = static_cast<T>(std::lround(std::min(top, std::max(0.0, s))));
      }
  return v;
}

/// The filter type of each row, read back from the file's IDAT stream.
std::vector<int> rowFilters(const std::vector<uint8_t>& png, size_t row_bytes, int height) {
  std::vector<uint8_t> idat;
  for (size_t at = 8; at + 12 <= png.size();) {
    const uint32_t length = (uint32_t(png[at]) << 24) | (uint32_t(png[at + 1]) << 16) | (uint32_t(png[at + 2]) << 8) | png[at + 3];
    if (std::memcmp(&png[at + 4], "IDAT", 4) == 0) idat.insert(idat.end(), &png[at + 8], &png[at + 8] + length);
    at += 12 + length;
  }
  std::vector<uint8_t> raw((row_bytes + 1) * height);
  uLongf size = raw.size();
  EXPECT_EQ(uncompress(raw.data(), &size, idat.data(), idat.size()), Z_OK);
  EXPECT_EQ(size, raw.size());
  std::vector<int> filters;
  for (int y = 0; y < height; ++y) filters.push_back(raw[y * (row_bytes + 1)]);
  return filters;
}

TEST(PngEncoder, EveryKindDecodesToTheSamePixelsWithEachFilterInUse) {
  std::array<int, 3> filters_used{};  // None, Sub, Up
  struct Kind {
    int channels, bits;
  };
  for (const Kind kind : {Kind{1, 8}, Kind{1, 16}, Kind{3, 8}})
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{1, 1}, {5, 3}, {64, 48}, {161, 121}}) {
      const std::string what = std::to_string(kind.channels) + "x" + std::to_string(kind.bits) + "-bit " +
                               std::to_string(w) + "x" + std::to_string(h);
      std::vector<uint8_t> png;
      std::vector<uint8_t> p8;
      std::vector<uint16_t> p16;
      if (kind.bits == 8) {
        p8 = testPixels<uint8_t>(w, h, kind.channels, unsigned(w * h));
        png = encodePng({p8.data(), w, h, kind.channels, 8});
      } else {
        p16 = testPixels<uint16_t>(w, h, 1, unsigned(w * h));
        png = encodePng({p16.data(), w, h, 1, 16});
      }
      const cv::Mat cv_image = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(cv_image.empty()) << what;
      ASSERT_EQ(cv_image.cols, w) << what;
      ASSERT_EQ(cv_image.rows, h) << what;
      ASSERT_EQ(cv_image.channels(), kind.channels) << what;
      ASSERT_EQ(cv_image.elemSize1(), size_t(kind.bits / 8)) << what;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int c = 0; c < kind.channels; ++c) {
            const size_t i = (size_t(y) * w + x) * kind.channels + c;
            // OpenCV keeps colour as BGR.
            const int got = kind.bits == 16 ? cv_image.at<uint16_t>(y, x)
                            : kind.channels == 1 ? cv_image.at<uint8_t>(y, x)
                                                 : cv_image.at<cv::Vec3b>(y, x)[2 - c];
            ASSERT_EQ(got, kind.bits == 16 ? int(p16[i]) : int(p8[i])) << what << " at (" << x << ", " << y << ")";
          }
      if (kind.channels == 1) {  // the grey fast path reads it too, to the same matrix
        const cv::Mat fast = decodeGreyPng(png.data(), png.size());
        ASSERT_FALSE(fast.empty()) << what;
        for (int y = 0; y < h; ++y)
          ASSERT_EQ(0, std::memcmp(fast.ptr(y), cv_image.ptr(y), w * cv_image.elemSize())) << what << ", row " << y;
      }
      for (int f : rowFilters(png, size_t(w) * kind.channels * kind.bits / 8, h)) {
        ASSERT_GE(f, 0);
        ASSERT_LE(f, 2);
        ++filters_used[f];
      }
    }
  for (int f = 0; f < 3; ++f) EXPECT_GT(filters_used[f], 0) << "filter type " << f << " never chosen";
}

TEST(PngEncoder, SmoothDepthCompressesFarBelowItsRawSize) {
  // A depth frame's worth of a slanted floor in millimetres: the filters and deflate must find
  // its regularity (raw, 2 bytes a pixel).
  const int w = 640, h = 480;
  std::vector<uint16_t> depth(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth[size_t(y) * w + x] = uint16_t(1000 + 3 * y + x / 8);
  const std::vector<uint8_t> png = encodePng({depth.data(), w, h, 1, 16});
  EXPECT_LT(png.size(), depth.size() * 2 / 20) << png.size() << " bytes";
}

TEST(PngEncoder, RefusesWhatItCannotWrite) {
  const uint16_t pixels[12] = {};
  EXPECT_THROW(encodePng({pixels, 2, 2, 2, 8}), std::invalid_argument);   // grey + alpha
  EXPECT_THROW(encodePng({pixels, 2, 2, 3, 16}), std::invalid_argument);  // 16-bit RGB
  EXPECT_THROW(encodePng({pixels, 2, 2, 1, 12}), std::invalid_argument);
  EXPECT_THROW(encodePng({pixels, 0, 2, 1, 8}), std::invalid_argument);
  EXPECT_THROW(encodePng({nullptr, 2, 2, 1, 8}), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::io::internal
