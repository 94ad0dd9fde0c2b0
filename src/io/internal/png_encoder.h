#pragma once
/// @file PNG encoding of the images semfuse writes — grey 8 or 16 bits, RGB 8 bits — with
/// libdeflate, the mirror of grey_png.h. Writing them through OpenCV loaded its image codecs,
/// whose Debian build pulls in GDAL, GDCM, OpenEXR, Poppler and ~140 other libraries: 0.11 s of
/// every start-up (docs/benchmarks.md), while `fuse` and `simulate` need no other format.

#include <cstdint>
#include <vector>

namespace semfuse::io::internal {

/// Pixels in memory, row-major without padding: `channels` samples per pixel (1: grey, 3: RGB),
/// each `bits` wide (8, or 16 in native byte order, for grey only).
struct PngPixels {
  const void* data = nullptr;
  int width = 0, height = 0;
  int channels = 1;
  int bits = 8;
};

/// The PNG file of `pixels`, not interlaced, each row filtered by the filter whose output has the
/// smallest sum of absolute values (the PNG specification's heuristic, as libpng's) among None,
/// Sub and Up: Average and Paeth shrank the simulator's frames by under 2 % more and made them
/// 5–10 % slower to decode, and fusion decodes every frame it reads (docs/benchmarks.md).
/// Throws std::invalid_argument for other channel counts or bit depths, or an empty image.
std::vector<uint8_t> encodePng(const PngPixels& pixels);

}  // namespace semfuse::io::internal
