#pragma once
/// @file Fusing a whole dataset: sensor selection, the scene's grid, integration of all frames,
/// and the per-sensor volumes handed to the networks.

#include "core/dataset.h"
#include "core/scene_volumes.h"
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
  /// Explicit scene bounds (min, max corners, world metres); see chooseSceneGrid.
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;
  /// Fuse on exactly this grid; overrides voxel_size_m and the bounds.
  std::optional<core::Grid> grid;
  IntegratorOptions integrator;
  bool features = false;  ///< also extract the per-voxel sensor features (FeatureExtractor)
  /// Fuse frames 0, k, 2k, … of every sensor (k ≥ 1): the paper's protocol takes the inputs
  /// from every 10th view and the ground truth from all (docs/metrics.md).
  int frame_step = 1;
  /// Sensors that split the trajectory between them (the paper's "half" rows): the i-th of the
  /// n listed fuses only the i-th of n consecutive, equal parts of its frames (then every
  /// frame_step-th of those); sensors not listed fuse all their frames. Empty: no split.
  std::vector<std::string> split_views;
};

/// The frames [first, end) of a sensor with `frames` frames under options.split_views.
std::pair<size_t, size_t> viewRange(const DatasetFusionOptions& options, const std::string& sensor, size_t frames);

/// Progress of a long run: `stage` names what is being done ("bounds", sensor name), `done`
/// of `total` units.
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

struct SceneGrid {
  /// The grid fusion is cropped to; none: unbounded, the grid is the box of what the frames
  /// observed (MultiSensorFuser::grid()).
  std::optional<core::Grid> grid;
  /// Where it came from: "grid" (given), "given" (bounds), "ground truth", "dataset" (its
  /// stored bounds) or "observed" (unbounded).
  std::string source;
};

/// The one rule that decides the grid of a scene, for every verb: options.grid if given; else
/// the box options.bounds_m at options.voxel_size_m; else the ground truth's grid when the
/// dataset has one at this voxel size (so that training targets and metrics align voxel for
/// voxel); else the dataset's stored bounds; else none — fusion is unbounded and nothing the
/// frames observe is cut off.
SceneGrid chooseSceneGrid(const core::Dataset& dataset, const DatasetFusionOptions& options);

struct DatasetFusion {
  std::unique_ptr<MultiSensorFuser> fuser;
  std::vector<std::string> sensor_names;
  std::string bounds_source;  ///< SceneGrid::source
  std::vector<double> integrate_seconds;  ///< per sensor
};

/// Throws std::invalid_argument for an unknown sensor name (listing the available ones), a
/// sensor without frames, or a grid too large for the available memory; errors from frame
/// loading (core::IoError naming the file) propagate.
DatasetFusion fuseDataset(const core::Dataset& dataset, const DatasetFusionOptions& options,
                          const ProgressFn& progress = {});

/// The fuser's per-sensor volumes as the networks take them (mean data terms, counts, and the
/// features when the fuser extracted them), with the label set; no ground truth attached.
core::SceneVolumes sceneVolumes(const MultiSensorFuser& fuser, const core::LabelSet& labels);

}  // namespace semfuse::fusion
