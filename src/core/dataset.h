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
  /// Optional scene bounds stored with the dataset (min, max corners, metres).
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;

  /// The sensor with this name; throws std::invalid_argument listing the available names.
  const SensorStream& sensor(const std::string& name) const;
};

}  // namespace semfuse::core
