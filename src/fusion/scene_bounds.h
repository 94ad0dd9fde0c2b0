#pragma once
/// @file Automatic scene bounds from the frames when none are given.

#include "core/sensor.h"

#include <Eigen/Core>
#include <utility>
#include <vector>

namespace semfuse::fusion {

struct BoundsOptions {
  int pixel_stride = 4;         ///< back-project every n-th pixel of every n-th row
  double min_depth_m = 0.05;    ///< measurements outside [min, max] are ignored (max 0: none)
  double max_depth_m = 0;
  double outlier_fraction = 0.001;  ///< trimmed per axis and side, against stray outliers
  double margin_m = 0.1;        ///< added on every side (keeps the band around the surface)
  int frame_step = 1;           ///< use frames 0, k, 2k, … (those that are fused)
};

/// Axis-aligned box (min, max corners, world metres) holding the back-projected depth of all
/// frames of the given sensors, per axis between the outlier_fraction and 1 − outlier_fraction
/// quantiles, padded by margin_m. Loads every frame_step-th frame once. Throws std::invalid_argument when no
/// frame has valid depth.
std::pair<Eigen::Vector3d, Eigen::Vector3d> estimateSceneBounds(
    const std::vector<const core::SensorStream*>& sensors, const BoundsOptions& options = {});

}  // namespace semfuse::fusion
