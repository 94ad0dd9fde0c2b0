#pragma once
/// @file Generated datasets: rooms, trajectories and simulated sensors assembled into
/// core::Datasets with ground truth, and the split of the rooms into train / val / test
/// (docs/simulator.md). Writing them to disk is io's (io/native_dataset.h).

#include "core/dataset.h"
#include "core/pose.h"
#include "core/scene_splits.h"
#include "sim/scene.h"
#include "sim/sensor_models.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace semfuse::sim {

struct SimulationOptions {
  int scenes = 1;
  uint64_t seed = 0;  ///< every random choice derives from it
  /// "MODEL[:WIDTHxHEIGHT][@HZ]", e.g. "kinect", "stereo-sgbm@15", "kinect:640x480@30".
  std::vector<std::string> sensors = {"perfect", "kinect", "stereo-sgbm"};
  int frames = 100;  ///< frames of the fastest sensor per scene
  int width = 320, height = 240;  ///< default image size
  double voxel_size_m = 0.05;     ///< of the ground truth
  std::vector<double> split = {0.7, 0.15, 0.15};  ///< train, val, test fractions
  /// Pitch range of the trajectories' wall views (degrees, TrajectoryOptions).
  double min_pitch_deg = -35, max_pitch_deg = 35;
  /// Rooms per floor (rows × cols, generateFloor): 1 × 1 is one room per scene; more makes every
  /// scene a floor of rooms side by side, walked through room by room with `frames` frames each.
  int floor_rows = 1, floor_cols = 1;

  /// Throws std::invalid_argument naming the offending option.
  void validate() const;
};

/// Parses one --sensors entry; throws std::invalid_argument naming a bad rate or resolution.
SensorSpec parseSensorSpec(const std::string& text, int width, int height);

/// The specs of options.sensors: names made unique ("kinect", "kinect-2"), and each sensor's
/// frame step from its rate (the trajectory is sampled at the fastest sensor's rate; slower
/// sensors use every n-th pose).
std::vector<SensorSpec> sensorSpecs(const SimulationOptions& options);

/// "scene_0007"
std::string sceneName(int index);

/// One generated room and its dataset. Frames are simulated lazily when loaded, each from its
/// own seed, so that they are reproducible in any order.
struct SimulatedScene {
  std::string name;
  uint64_t seed = 0;  ///< of the room (derived from the options' seed and the index)
  std::shared_ptr<const Scene> scene;
  std::vector<core::RigidTransform> trajectory;  ///< at the fastest sensor's rate
  /// The sensors' streams, the room's bounds and its ground truth on
  /// Grid::fromBounds(bounds, options.voxel_size_m).
  core::Dataset dataset;
};

/// Room `index` of a simulation with these options and `specs` (sensorSpecs(options)).
SimulatedScene simulateScene(const SimulationOptions& options, const std::vector<SensorSpec>& specs,
                             int index);

/// A user's scene (sim/mesh_scene.h) as a dataset named `name`: observed along `poses` (at
/// the fastest sensor's rate), or along a generated trajectory of options.frames poses when
/// `poses` is empty; sensors, seeds and ground truth as simulateScene.
SimulatedScene simulateUserScene(const SimulationOptions& options, const std::vector<SensorSpec>& specs,
                                 std::shared_ptr<const Scene> scene, const std::string& name,
                                 std::vector<core::RigidTransform> poses);

/// The split of options.scenes rooms: a seeded shuffle, then train / val / test by the given
/// fractions, with at least one test room and, given three rooms or more, one validation room
/// (unless their fraction is 0).
core::SceneSplits splitScenes(const SimulationOptions& options);

/// The scene's render mesh with one vertex triple per triangle, coloured by its class.
core::TriangleMesh classColouredMesh(const Scene& scene);

}  // namespace semfuse::sim
