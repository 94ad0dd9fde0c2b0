#include "core/dataset.h"

#include <stdexcept>

namespace semfuse::core {

const SensorStream& Dataset::sensor(const std::string& name) const {
  std::string names;
  for (const auto& s : sensors) {
    if (s.info().name == name) return s;
    names += (names.empty() ? "" : ", ") + s.info().name;
  }
  throw std::invalid_argument("dataset '" + root + "' has no sensor '" + name +
                              "' (available: " + names + ")");
}

Dataset geometryOnly(Dataset ds) {
  const int free_label = ds.labels.freeLabel();
  ds.labels = LabelSet::geometry();
  if (ds.ground_truth)
    for (uint8_t& l : ds.ground_truth->labels)
      if (l != kUnknownLabel) l = l == free_label ? 1 : 0;
  for (SensorStream& s : ds.sensors) {
    s = s.transformed([](Frame f) {
      f.labels = LabelImage();
      f.label_probs = Image<float>();
      return f;
    });
  }
  return ds;
}

std::optional<LabelVolume> Dataset::visibleGroundTruth() const {
  if (!ground_truth || ground_truth_visible.empty()) return std::nullopt;
  if (ground_truth_visible.size() != ground_truth->labels.size())
    throw std::invalid_argument("dataset '" + root + "': the visibility mask does not match the ground truth");
  LabelVolume visible = *ground_truth;
  for (size_t v = 0; v < visible.labels.size(); ++v)
    if (!ground_truth_visible[v]) visible.labels[v] = kUnknownLabel;
  return visible;
}

}  // namespace semfuse::core
