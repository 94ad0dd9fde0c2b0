#pragma once
/// @file Opening a dataset in any supported layout.

#include "core/dataset.h"

#include <string>

namespace semfuse::io {

enum class DatasetFormat { kAuto, kNative, kSevenScenes, kTum, kScanNet, kNyuSscnet };

/// Parses "auto", "native", "7scenes", "tum", "scannet", "nyu"; throws std::invalid_argument otherwise.
DatasetFormat parseDatasetFormat(const std::string& name);
std::string formatName(DatasetFormat format);

/// Detects the layout of `path` (a directory, or a ScanNet `.sens` file): native if it holds
/// dataset.json; 7-Scenes if it (or its rgbd-frames/) holds frame-*.depth.png; TUM if it holds
/// depth.txt and groundtruth.txt; ScanNet if it holds intrinsic/ and depth/ or is a .sens file;
/// NYU + SSCNet if it holds depth.png, labels13.png and gt_volume.npz (io/nyu_sscnet.h).
/// Throws core::IoError naming the path when none matches.
DatasetFormat detectDatasetFormat(const std::string& path);

/// Opens the dataset (frames are loaded lazily, see core::SensorStream). Throws core::IoError
/// naming the offending file for missing/unreadable files and malformed content, and
/// std::invalid_argument for invalid poses or intrinsics (message names the file).
core::Dataset openDataset(const std::string& path, DatasetFormat format = DatasetFormat::kAuto);

}  // namespace semfuse::io
