#pragma once
/// @file A scene as the networks read it: dense boxes cut on demand, so that a scene larger
/// than memory never has to be dense as a whole (the sparse fused blocks, fusion/fused_scene_tiles.h)
/// and a box that nobody observed can be recognised without cutting it.

#include "core/grid.h"
#include "core/label_set.h"
#include "core/scene_volumes.h"

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

namespace semfuse::core {

class SceneTiles {
 public:
  struct Sensor {
    std::string name;
    bool features = false;  ///< whether cut() fills its features (and mean depths)
  };

  virtual ~SceneTiles() = default;

  /// The whole scene; boxes are given in its voxel coordinates.
  const Grid& grid() const { return grid_; }
  const LabelSet& labels() const { return labels_; }
  const std::vector<Sensor>& sensors() const { return sensors_; }
  /// Index of the sensor with this name, or −1.
  int findSensor(const std::string& name) const;

  /// The volumes of the voxel box [lo, hi) of grid() (x, y, z; hi > lo). The box may reach
  /// beyond grid(): voxels there are unobserved (all zero), as the networks' zero padding.
  /// No ground truth; the transform (setCutTransform) is applied.
  SceneVolumes cut(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;
  /// Whether some sensor may have observed a voxel of the box [lo, hi), without cutting it:
  /// never false when one did (a box reported unobserved cuts to all zeros); storage may make
  /// it true for a box that only touches observed storage (a fused 8³ block).
  virtual bool observedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const = 0;
  /// Sensor `s`'s observation counts n_s on grid().
  virtual std::vector<float> count(size_t s) const = 0;
  /// Per voxel of grid(), the sum of the sensors' counts.
  std::vector<float> totalCount() const;

  /// Applied to every cut before it is returned: hand-crafted sensor weights computed from the
  /// cut's own mean depths (pipeline/fusion_weights.h).
  void setCutTransform(std::function<void(SceneVolumes&)> transform) { transform_ = std::move(transform); }

 protected:
  SceneTiles(const Grid& grid, LabelSet labels, std::vector<Sensor> sensors);
  /// Sensor `s` on `box` (grid() voxels [lo, hi) as a grid of its own).
  virtual SensorVolumes cutSensor(size_t s, const Grid& box, const Eigen::Vector3i& lo,
                                  const Eigen::Vector3i& hi) const = 0;

 private:
  Grid grid_;
  LabelSet labels_;
  std::vector<Sensor> sensors_;
  std::function<void(SceneVolumes&)> transform_;
};

/// The tiles of a scene already dense in memory (referenced, not copied: it must outlive them;
/// its arrays must match its grid, SceneVolumes::validate).
class DenseSceneTiles : public SceneTiles {
 public:
  explicit DenseSceneTiles(const SceneVolumes& scene);

  bool observedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const override;
  std::vector<float> count(size_t s) const override;

 protected:
  SensorVolumes cutSensor(size_t s, const Grid& box, const Eigen::Vector3i& lo,
                          const Eigen::Vector3i& hi) const override;

 private:
  const SceneVolumes& scene_;
};

}  // namespace semfuse::core
