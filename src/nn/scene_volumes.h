#pragma once
/// @file The network's input for one scene: every sensor's fused data term, observation count
/// and raw features on one grid, plus the ground truth when training. Torch-free.

#include "core/dataset.h"
#include "core/grid.h"
#include "core/label_volume.h"
#include "fusion/multi_sensor_fuser.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::nn {

struct SensorVolumes {
  std::string name;
  std::vector<float> data_term;  ///< numVoxels × K, the mean data term f_s / max(n_s, 1)
  std::vector<float> count;      ///< n_s, frames that updated the voxel (0 = unobserved)
  std::vector<float> features;   ///< numVoxels × 13 (core::FeatureVolume::features()), or empty
};

struct SceneVolumes {
  core::Grid grid;
  std::vector<std::string> classes;  ///< free space excluded; K = classes.size() + 1
  std::vector<SensorVolumes> sensors;
  std::optional<core::LabelVolume> ground_truth;  ///< on `grid`

  int numLabels() const { return static_cast<int>(classes.size()) + 1; }
  /// Index of the sensor with this name, or −1.
  int findSensor(const std::string& name) const;
  /// Throws std::invalid_argument when array sizes disagree with the grid.
  void validate() const;
};

/// The fuser's per-sensor volumes (features only if the fuser extracted them).
SceneVolumes sceneVolumesFromFuser(const fusion::MultiSensorFuser& fuser,
                                   const std::vector<std::string>& classes);

/// Settings of the fusion that produces a model's input.
struct SceneFusionSettings {
  double voxel_size_m = 0.05;
  double band_voxels = 2.0;
  bool features = true;
};

using SceneProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

/// Fuses `sensors` of `dataset` one by one; on the ground truth's grid when the dataset has one
/// (and its voxel size equals settings.voxel_size_m), else on bounds from the dataset/frames.
/// A named sensor without frames gets all-zero volumes (unobserved everywhere) and a warning on
/// stderr; an unknown name throws std::invalid_argument listing the available ones.
/// With `cache_dir` non-empty, each sensor's volumes are read from / written to
/// cache_dir/<sensor>-<key>.npz (key = voxel size, band, features, format version).
SceneVolumes fuseScene(const core::Dataset& dataset, const std::vector<std::string>& sensors,
                       const SceneFusionSettings& settings, const std::string& cache_dir = "",
                       const SceneProgressFn& progress = {});

}  // namespace semfuse::nn
