#pragma once
/// @file A scene observed by several sensors, with optional ground truth.

#include "core/label_set.h"
#include "core/label_volume.h"
#include "core/sensor.h"

#include <optional>
#include <string>
#include <vector>

namespace semfuse::core {

struct Dataset {
  std::string name;
  std::string root;  ///< where it was read from
  /// The semantic classes (free space last); real data without semantics uses {"occupied"}.
  LabelSet labels;
  std::vector<SensorStream> sensors;
  /// Optional ground-truth label volume (values index `labels`, or kUnknownLabel).
  std::optional<LabelVolume> ground_truth;
  /// Optional, one per ground-truth voxel: 1 where a dense perfect-sensor trajectory observes
  /// the voxel (inside the band of a surface or in the free space in front of it), the paper's
  /// "visible" ground truth (docs/metrics.md); empty when the dataset does not say.
  std::vector<uint8_t> ground_truth_visible;
  /// Optional scene bounds stored with the dataset (min, max corners, metres).
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;

  /// The ground truth restricted to its visible voxels (the others unknown), or nullopt when the
  /// dataset has no ground truth or no visibility mask.
  std::optional<LabelVolume> visibleGroundTruth() const;
  /// The sensor with this name; throws std::invalid_argument listing the available names.
  const SensorStream& sensor(const std::string& name) const;
};

/// The dataset as geometry alone, the label set of real data without semantics (K = 2:
/// "occupied", free): every class of the ground truth becomes occupied (unknown stays unknown,
/// the visibility mask is kept) and frames lose their 2D labels and probabilities, so that
/// fusion's data term is the geometric one. Models trained this way reconstruct real depth
/// without segmentation (7-Scenes, TUM).
Dataset geometryOnly(Dataset dataset);

}  // namespace semfuse::core
