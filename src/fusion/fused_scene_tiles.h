#pragma once
/// @file A fused scene read tile by tile straight from the fuser's sparse blocks: a network's
/// input never has to be dense over the whole scene, and tiles nobody observed are known as such.

#include "core/block_volume.h"
#include "core/scene_tiles.h"
#include "fusion/multi_sensor_fuser.h"

#include <memory>
#include <string>
#include <vector>

namespace semfuse::fusion {

/// One sensor's volumes on any lattice box `box` — mean data term, count and, when the blocks
/// have them, features and mean depths — cut from its blocks (unobserved outside them).
core::SensorVolumes sensorVolumes(const std::string& name, const core::BlockVolume& blocks, const core::Grid& box);

/// The tiles of `fuser`'s scene on fuser->grid(), for `sensors` in that order; a named sensor
/// the fuser does not have (no frames) is unobserved everywhere.
class FusedSceneTiles : public core::SceneTiles {
 public:
  FusedSceneTiles(std::shared_ptr<const MultiSensorFuser> fuser, const core::LabelSet& labels,
                  const std::vector<std::string>& sensors);

  bool observedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const override;
  std::vector<float> count(size_t s) const override;

 protected:
  core::SensorVolumes cutSensor(size_t s, const core::Grid& box, const Eigen::Vector3i& lo,
                                const Eigen::Vector3i& hi) const override;

 private:
  std::shared_ptr<const MultiSensorFuser> fuser_;
  std::vector<int> fuser_index_;  ///< per sensor, its index in the fuser or −1
  Eigen::Vector3i offset_;        ///< lattice voxel of grid()'s voxel (0, 0, 0)
};

}  // namespace semfuse::fusion
