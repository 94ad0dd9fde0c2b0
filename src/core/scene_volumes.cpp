#include "core/scene_volumes.h"

#include "core/error.h"
#include "core/feature_volume.h"

namespace semfuse::core {

SensorVolumes SensorVolumes::unobserved(const std::string& name, const Grid& grid, int num_labels,
                                        bool features) {
  const size_t n = static_cast<size_t>(grid.numVoxels());
  SensorVolumes v;
  v.name = name;
  v.data_term.assign(n * static_cast<size_t>(num_labels), 0.f);
  v.count.assign(n, 0.f);
  if (features) v.features.assign(n * kNumFeatures, 0.f);
  return v;
}

int SceneVolumes::findSensor(const std::string& name) const {
  for (size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<uint8_t> SceneVolumes::observed() const {
  std::vector<uint8_t> obs(static_cast<size_t>(grid.numVoxels()), 0);
  for (const auto& s : sensors)
    for (size_t v = 0; v < obs.size(); ++v) obs[v] |= s.count[v] > 0;
  return obs;
}

std::vector<float> SceneVolumes::totalCount() const {
  std::vector<float> count(static_cast<size_t>(grid.numVoxels()), 0.f);
  for (const auto& s : sensors)
    for (size_t v = 0; v < count.size(); ++v) count[v] += s.count[v];
  return count;
}

void SceneVolumes::validate() const {
  const size_t n = static_cast<size_t>(grid.numVoxels());
  const size_t K = static_cast<size_t>(labels.numLabels());
  for (const auto& s : sensors) {
    SEMFUSE_CHECK(s.data_term.size() == n * K && s.count.size() == n,
                  "scene volumes: sensor '" + s.name + "' does not match the grid");
    SEMFUSE_CHECK(s.features.empty() || s.features.size() == n * kNumFeatures,
                  "scene volumes: features of sensor '" + s.name + "' do not match the grid");
    SEMFUSE_CHECK((s.mean_depth.empty() || s.mean_depth.size() == n) && (s.weight.empty() || s.weight.size() == n),
                  "scene volumes: mean depth or weights of sensor '" + s.name + "' do not match the grid");
  }
  if (ground_truth)
    SEMFUSE_CHECK(ground_truth->labels.size() == n, "scene volumes: ground truth does not match the grid");
}

}  // namespace semfuse::core
