#include "fusion/fused_scene_tiles.h"

#include "core/error.h"
#include "fusion/labelling.h"

namespace semfuse::fusion {

core::SensorVolumes sensorVolumes(const std::string& name, const core::BlockVolume& blocks, const core::Grid& box) {
  core::SensorVolumes v;
  v.name = name;
  v.data_term = uniformDataTerm({&blocks}, box);
  {
    const std::vector<uint32_t> count = blocks.count(box);
    v.count.assign(count.begin(), count.end());
  }
  if (blocks.hasFeatures()) {
    const core::FeatureVolume features = blocks.features(box);
    v.features = features.features();
    v.mean_depth = features.meanDepth();
  }
  return v;
}

namespace {

std::vector<core::SceneTiles::Sensor> tileSensors(const MultiSensorFuser& fuser, const std::vector<std::string>& sensors) {
  std::vector<core::SceneTiles::Sensor> out;
  for (const auto& name : sensors) out.push_back({name, fuser.featuresEnabled()});
  return out;
}

}  // namespace

FusedSceneTiles::FusedSceneTiles(std::shared_ptr<const MultiSensorFuser> fuser, const core::LabelSet& labels,
                                 const std::vector<std::string>& sensors)
    : core::SceneTiles(fuser->grid(), labels, tileSensors(*fuser, sensors)), fuser_(std::move(fuser)) {
  SEMFUSE_CHECK(labels.numLabels() == fuser_->numLabels(), "FusedSceneTiles: the labels are not the fuser's");
  for (const auto& name : sensors) {
    int index = -1;
    for (size_t s = 0; s < fuser_->numSensors(); ++s)
      if (fuser_->sensorName(s) == name) index = static_cast<int>(s);
    fuser_index_.push_back(index);
  }
  offset_ = fuser_->lattice().offsetOf(grid());
}

bool FusedSceneTiles::observedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  for (int index : fuser_index_)
    if (index >= 0 && fuser_->blocks(static_cast<size_t>(index)).allocatedIn(offset_ + lo, offset_ + hi)) return true;
  return false;
}

std::vector<float> FusedSceneTiles::count(size_t s) const {
  const int index = fuser_index_.at(s);
  if (index < 0) return std::vector<float>(static_cast<size_t>(grid().numVoxels()), 0.f);
  const std::vector<uint32_t> n = fuser_->blocks(static_cast<size_t>(index)).count(grid());
  return {n.begin(), n.end()};
}

core::SensorVolumes FusedSceneTiles::cutSensor(size_t s, const core::Grid& box, const Eigen::Vector3i& /*lo*/,
                                               const Eigen::Vector3i& /*hi*/) const {
  const int index = fuser_index_.at(s);
  const std::string& name = sensors()[s].name;
  if (index < 0) return core::SensorVolumes::unobserved(name, box, labels().numLabels(), sensors()[s].features);
  return sensorVolumes(name, fuser_->blocks(static_cast<size_t>(index)), box);
}

}  // namespace semfuse::fusion
