#pragma once
/// @file One NYU Depth V2 frame with SSCNet's semantic-scene-completion ground truth, in the
/// layout docs/dataset-format.md describes (the real frame the tests use): depth.png
/// (16-bit, millimetres), labels13.png (the 13-class NYU labels), camera-intrinsics.txt (3×3),
/// pose.txt (4×4 camera-to-world) and gt_volume.npz (SSCNet-11 labels [z, y, x], 2 cm).

#include "core/dataset.h"

#include <array>
#include <cstdint>
#include <string>

namespace semfuse::io {

/// The 13-class NYU label id → SSCNet-11 id (0 void → 255 ignore): the published
/// 40 → 13 and 40 → 36 → 11 maps composed (docs/dataset-format.md lists where they agree).
constexpr std::array<uint8_t, 14> kNyu13ToSscnet11{255, 6, 11, 1, 5, 2, 10, 11, 11, 7, 8, 9, 3, 4};

/// Whether `dir` holds that layout (depth.png, labels13.png and gt_volume.npz).
bool isNyuSscnet(const std::string& dir);

/// The frame as a dataset: one sensor "kinect" (model "real-kinect") with one frame, the
/// SSCNet-11 classes (core::sscnetClasses(), free space last), 2D labels mapped 13 → 11, and the
/// ground-truth volume on its own grid (0 empty → free, 1…11 → classes, 255 → unknown). Throws
/// core::IoError naming the file that is missing or malformed.
core::Dataset readNyuSscnet(const std::string& dir);

}  // namespace semfuse::io
