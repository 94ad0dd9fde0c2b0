#include "io/internal/grey_png.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/test_data.h"

namespace semfuse::io::internal {
namespace {

namespace fs = std::filesystem;

std::vector<uint8_t> slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// The oracle: what OpenCV (libpng) decodes from the same bytes.
cv::Mat openCv(const std::vector<uint8_t>& png) { return cv::imdecode(png, cv::IMREAD_UNCHANGED); }

void expectSameImage(const cv::Mat& a, const cv::Mat& b, const std::string& what) {
  ASSERT_FALSE(a.empty()) << what;
  ASSERT_FALSE(b.empty()) << what;
  ASSERT_EQ(a.type(), b.type()) << what;
  ASSERT_EQ(a.size(), b.size()) << what;
  for (int y = 0; y < a.rows; ++y)
    ASSERT_EQ(0, std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize())) << what << ", row " << y;
}

void appendChunk(std::vector<uint8_t>* png, const char* type, const std::vector<uint8_t>& body, bool bad_crc = false) {
  const auto put32 = [png](uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) png->push_back(uint8_t(v >> s));
  };
  put32(uint32_t(body.size()));
  const size_t start = png->size();
  png->insert(png->end(), type, type + 4);
  png->insert(png->end(), body.begin(), body.end());
  uint32_t crc = uint32_t(crc32(0L, png->data() + start, uInt(body.size() + 4)));
  put32(bad_crc ? crc ^ 1u : crc);
}

/// A PNG written by hand (PNG specification §5, §9): grey samples `pixels` (big-endian for 16
/// bits), row y filtered with filter type filters[y % filters.size()], deflated with zlib.
struct HandPng {
  int width = 7, height = 9, bit_depth = 16, colour_type = 0, interlace = 0;
  std::vector<int> filters = {0, 1, 2, 3, 4};
  bool transparency = false, bad_idat_crc = false, split_idat = true;

  uint32_t sample(int x, int y) const {  // varied, with steps and runs
    const uint32_t v = uint32_t((x * 7919 + y * 104729 + (x * y) * 31) ^ (x > 3 ? 0x5a5a : 0));
    return bit_depth == 8 ? v & 0xff : v & 0xffff;
  }

  std::vector<uint8_t> encode() const {
    const int bpp = bit_depth / 8 * (colour_type == 2 ? 3 : 1);
    const size_t stride = size_t(width) * bpp;
    std::vector<std::vector<uint8_t>> rows(height, std::vector<uint8_t>(stride));
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        for (int c = 0; c < bpp / (bit_depth / 8); ++c) {
          const uint32_t v = sample(x + c, y);
          uint8_t* p = &rows[y][size_t(x) * bpp + size_t(c) * (bit_depth / 8)];
          if (bit_depth == 16) {
            p[0] = uint8_t(v >> 8);
            p[1] = uint8_t(v);
          } else {
            p[0] = uint8_t(v);
          }
        }
    std::vector<uint8_t> raw;
    const std::vector<uint8_t> zero(stride, 0);
    for (int y = 0; y < height; ++y) {
      const int f = filters[size_t(y) % filters.size()];
      raw.push_back(uint8_t(f));
      const std::vector<uint8_t>& cur = rows[y];
      const std::vector<uint8_t>& up = y > 0 ? rows[y - 1] : zero;
      for (size_t x = 0; x < stride; ++x) {
        const int a = x >= size_t(bpp) ? cur[x - bpp] : 0, b = up[x], c = x >= size_t(bpp) ? up[x - bpp] : 0;
        int predictor = 0;
        if (f == 1) predictor = a;
        if (f == 2) predictor = b;
        if (f == 3) predictor = (a + b) / 2;
        if (f == 4) {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
        }
        raw.push_back(uint8_t(cur[x] - predictor));
      }
    }
    uLongf zsize = compressBound(uLong(raw.size()));
    std::vector<uint8_t> z(zsize);
    EXPECT_EQ(compress2(z.data(), &zsize, raw.data(), uLong(raw.size()), 9), Z_OK);
    z.resize(zsize);

    std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    std::vector<uint8_t> ihdr;
    for (uint32_t v : {uint32_t(width), uint32_t(height)})
      for (int s = 24; s >= 0; s -= 8) ihdr.push_back(uint8_t(v >> s));
    ihdr.insert(ihdr.end(), {uint8_t(bit_depth), uint8_t(colour_type), 0, 0, uint8_t(interlace)});
    appendChunk(&png, "IHDR", ihdr);
    appendChunk(&png, "tEXt", {'C', 'o', 'm', 'm', 'e', 'n', 't', 0, 'h', 'i'});  // ancillary: skipped
    if (transparency) appendChunk(&png, "tRNS", {0, 0});
    const size_t half = split_idat ? z.size() / 2 : z.size();
    appendChunk(&png, "IDAT", std::vector<uint8_t>(z.begin(), z.begin() + half), bad_idat_crc);
    if (half < z.size()) appendChunk(&png, "IDAT", std::vector<uint8_t>(z.begin() + half, z.end()));
    appendChunk(&png, "IEND", {});
    return png;
  }
};

TEST(GreyPng, EveryFilterTypeAt8And16BitsDecodesAsOpenCvDoes) {
  // Widths around the 16-byte steps of the vectorised filters, at both sample sizes.
  for (int width : {7, 8, 16, 23, 69})
  for (int bits : {8, 16})
    for (int filter : {0, 1, 2, 3, 4}) {
      HandPng h;
      h.width = width;
      h.bit_depth = bits;
      h.filters = {filter};
      const std::vector<uint8_t> png = h.encode();
      const cv::Mat mine = decodeGreyPng(png.data(), png.size());
      const std::string what = std::to_string(width) + " wide, " + std::to_string(bits) + "-bit, filter " +
                               std::to_string(filter);
      expectSameImage(mine, openCv(png), what);
      // And the samples themselves, not only agreement with OpenCV.
      for (int y = 0; y < h.height; ++y)
        for (int x = 0; x < h.width; ++x)
          ASSERT_EQ(bits == 8 ? uint32_t(mine.at<uint8_t>(y, x)) : uint32_t(mine.at<uint16_t>(y, x)), h.sample(x, y))
              << what << " at " << x << "," << y;
    }
  HandPng mixed;  // filters changing row by row, one IDAT
  mixed.split_idat = false;
  mixed.width = 1;  // a single pixel per row: Sub, Average and Paeth see no left neighbour
  const std::vector<uint8_t> png = mixed.encode();
  expectSameImage(decodeGreyPng(png.data(), png.size()), openCv(png), "one column, mixed filters");
}

TEST(GreyPng, OtherKindsAndBrokenFilesAreLeftToOpenCv) {
  const auto declined = [](const HandPng& h) {
    const std::vector<uint8_t> png = h.encode();
    return decodeGreyPng(png.data(), png.size()).empty();
  };
  HandPng colour;
  colour.colour_type = 2;
  colour.bit_depth = 8;
  EXPECT_TRUE(declined(colour));
  HandPng interlaced;
  interlaced.interlace = 1;
  EXPECT_TRUE(declined(interlaced));
  HandPng transparent;
  transparent.transparency = true;
  EXPECT_TRUE(declined(transparent));
  HandPng corrupt;
  corrupt.bad_idat_crc = true;
  EXPECT_TRUE(declined(corrupt));

  const std::vector<uint8_t> good = HandPng{}.encode();
  for (size_t cut : {size_t(0), size_t(7), size_t(40), good.size() / 2, good.size() - 12, good.size() - 1})
    EXPECT_TRUE(decodeGreyPng(good.data(), cut).empty()) << "truncated to " << cut << " bytes";
  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;  // inside the deflate data: the chunk CRC no longer matches
  EXPECT_TRUE(decodeGreyPng(flipped.data(), flipped.size()).empty());
  const std::string jpeg_like = "\xff\xd8\xff\xe0 not a png at all, but long enough to be looked at";
  EXPECT_TRUE(decodeGreyPng(reinterpret_cast<const uint8_t*>(jpeg_like.data()), jpeg_like.size()).empty());
}

TEST(GreyPngRealData, SevenScenesDepthAndNyuLabelsDecodeAsOpenCvDoes) {
  SEMFUSE_REQUIRE_DATA("7scenes-50");
  SEMFUSE_REQUIRE_DATA("nyu-0001");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(test::sharedData("7scenes-50") / "rgbd-frames"))
    if (e.path().string().find(".depth.png") != std::string::npos) files.push_back(e.path());
  ASSERT_EQ(files.size(), 50u);
  files.push_back(test::sharedData("nyu-0001") / "depth.png");
  files.push_back(test::sharedData("nyu-0001") / "labels13.png");
  for (const fs::path& f : files) {
    const std::vector<uint8_t> png = slurp(f);
    expectSameImage(decodeGreyPng(png.data(), png.size()), openCv(png), f.string());
  }
}

}  // namespace
}  // namespace semfuse::io::internal
