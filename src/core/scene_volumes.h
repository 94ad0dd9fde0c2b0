#pragma once
/// @file A scene as the networks see it: every sensor's mean data term, observation count and
/// raw features on one grid, plus the ground truth when training. Produced by fusion
/// (fusion::sceneVolumes), cached by io (io/scene_cache.h), consumed by nn.

#include "core/grid.h"
#include "core/label_set.h"
#include "core/label_volume.h"

#include <optional>
#include <string>
#include <vector>

namespace semfuse::core {

struct SensorVolumes {
  std::string name;
  std::vector<float> data_term;  ///< numVoxels × K, the mean data term f_s / max(n_s, 1)
  std::vector<float> count;      ///< n_s, frames that updated the voxel (0 = unobserved)
  std::vector<float> features;   ///< numVoxels × kNumFeatures (FeatureVolume::features()), or empty
  /// Mean measured depth per voxel (FeatureVolume::meanDepth(); fused with features, not cached), or empty.
  std::vector<float> mean_depth;
  /// Hand-crafted fusion weights w_s per voxel (0 where unobserved) that a standard-fusion model
  /// uses instead of its uniform mean (Σ_s w_s f_s / Σ_s w_s), or empty: pipeline/fusion_weights.h.
  std::vector<float> weight;

  /// All-zero volumes (unobserved everywhere): a sensor without frames.
  static SensorVolumes unobserved(const std::string& name, const Grid& grid, int num_labels,
                                  bool features);
};

struct SceneVolumes {
  Grid grid;
  LabelSet labels;
  std::vector<SensorVolumes> sensors;
  std::optional<LabelVolume> ground_truth;  ///< on `grid`

  /// Index of the sensor with this name, or −1.
  int findSensor(const std::string& name) const;
  /// Voxels observed by any sensor (count > 0).
  std::vector<uint8_t> observed() const;
  /// Per voxel, the sum of the sensors' counts.
  std::vector<float> totalCount() const;
  /// Throws std::invalid_argument when array sizes disagree with the grid.
  void validate() const;
};

}  // namespace semfuse::core
