#pragma once
/// @file Fusing a whole dataset: sensor selection, grid from bounds, integration of all frames.

#include "core/dataset.h"
#include "fusion/multi_sensor_fuser.h"

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::fusion {

struct DatasetFusionOptions {
  double voxel_size_m = 0.05;
  std::vector<std::string> sensors;  ///< empty: all sensors of the dataset
  /// Explicit scene bounds (min, max corners, world metres); else the dataset's own bounds,
  /// else estimated from the frames (estimateSceneBounds).
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;
  /// Fuse on exactly this grid (e.g. the ground truth's, so that training targets align voxel
  /// for voxel); overrides voxel_size_m and the bounds.
  std::optional<core::Grid> grid;
  IntegratorOptions integrator;
  bool features = false;  ///< also extract the per-voxel sensor features (FeatureExtractor)
};

/// Progress of a long run: `stage` names what is being done ("bounds", sensor name), `done`
/// of `total` units.
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

struct DatasetFusion {
  std::unique_ptr<MultiSensorFuser> fuser;
  std::vector<std::string> sensor_names;
  std::string bounds_source;  ///< "given", "dataset" or "estimated"
  double bounds_seconds = 0;
  std::vector<double> integrate_seconds;  ///< per sensor
};

/// Throws std::invalid_argument for an unknown sensor name (listing the available ones), a
/// sensor without frames, or a grid too large for the available memory; errors from frame
/// loading (core::IoError naming the file) propagate.
DatasetFusion fuseDataset(const core::Dataset& dataset, const DatasetFusionOptions& options,
                          const ProgressFn& progress = {});

}  // namespace semfuse::fusion
