#include "fusion/dataset_fusion.h"

#include "core/memory.h"
#include "core/timer.h"
#include "fusion/fused_scene_tiles.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace semfuse::fusion {

SceneGrid chooseSceneGrid(const core::Dataset& dataset, const DatasetFusionOptions& options) {
  SceneGrid out;
  const double vs = options.voxel_size_m;
  if (options.grid) {
    out.grid = *options.grid;
    out.source = "grid";
  } else if (options.bounds_m) {
    out.grid = core::Grid::fromBounds(options.bounds_m->first, options.bounds_m->second, vs);
    out.source = "given";
  } else if (dataset.ground_truth &&
             std::abs(dataset.ground_truth->grid.voxel_size_m - vs) < 1e-9 * vs) {
    out.grid = dataset.ground_truth->grid;
    out.source = "ground truth";
  } else if (dataset.bounds_m) {
    out.grid = core::Grid::fromBounds(dataset.bounds_m->first, dataset.bounds_m->second, vs);
    out.source = "dataset";
  } else {
    out.source = "observed";
  }
  return out;
}

std::pair<size_t, size_t> viewRange(const DatasetFusionOptions& options, const std::string& sensor, size_t frames) {
  const auto& parts = options.split_views;
  const auto it = std::find(parts.begin(), parts.end(), sensor);
  if (it == parts.end()) return {0, frames};
  const size_t i = static_cast<size_t>(it - parts.begin()), n = parts.size();
  return {frames * i / n, frames * (i + 1) / n};
}

DatasetFusion fuseDataset(const core::Dataset& dataset, const DatasetFusionOptions& options,
                          const ProgressFn& progress) {
  if (options.frame_step < 1) throw std::invalid_argument("the frame step must be at least 1");
  DatasetFusion out;
  std::vector<const core::SensorStream*> streams;
  if (options.sensors.empty()) {
    for (const auto& s : dataset.sensors) streams.push_back(&s);
  } else {
    for (const auto& name : options.sensors) streams.push_back(&dataset.sensor(name));
  }
  if (streams.empty()) throw std::invalid_argument("dataset '" + dataset.root + "' has no sensors");
  for (const auto* s : streams) {
    if (s->size() == 0)
      throw std::invalid_argument("sensor '" + s->info().name + "' of dataset '" + dataset.root +
                                  "' has no frames");
    out.sensor_names.push_back(s->info().name);
  }

  if (!(options.voxel_size_m > 0) || !std::isfinite(options.voxel_size_m))
    throw std::invalid_argument("the voxel size must be positive");
  const SceneGrid grid = chooseSceneGrid(dataset, options);
  out.bounds_source = grid.source;
  const int K = dataset.labels.numLabels();
  out.fuser = grid.grid ? std::make_unique<MultiSensorFuser>(*grid.grid, K, out.sensor_names, options.integrator)
                        : std::make_unique<MultiSensorFuser>(core::VoxelLattice{Eigen::Vector3d::Zero(), options.voxel_size_m},
                                                             K, out.sensor_names, options.integrator);
  if (options.features) out.fuser->enableFeatures();
  for (size_t s = 0; s < streams.size(); ++s) {
    const core::Stopwatch clock;
    const std::string& name = out.sensor_names[s];
    const auto [first, end] = viewRange(options, name, streams[s]->size());
    out.fuser->integrateStream(s, *streams[s], [&](size_t done, size_t total) {
      if (progress) progress(name, done, total);
    }, static_cast<size_t>(options.frame_step), first, end);
    out.integrate_seconds.push_back(clock.seconds());
  }
  if (!out.fuser->bounded() && !out.fuser->observedAnything())
    throw std::invalid_argument("dataset '" + dataset.root + "': no frame of the fused sensors has valid depth in range, "
                                "so the scene has no extent");
  return out;
}

core::SceneVolumes sceneVolumes(const MultiSensorFuser& fuser, const core::LabelSet& labels) {
  core::SceneVolumes scene;
  scene.grid = fuser.grid();
  scene.labels = labels;
  const uint64_t per_sensor = 4 * (uint64_t(labels.numLabels()) + 1 + (fuser.featuresEnabled() ? core::kNumFeatures + 1 : 0));
  core::checkAllocation(uint64_t(scene.grid.numVoxels()) * per_sensor * fuser.numSensors(),
                        "the dense input volumes of " + scene.grid.describe());
  for (size_t s = 0; s < fuser.numSensors(); ++s)
    scene.sensors.push_back(sensorVolumes(fuser.sensorName(s), fuser.blocks(s), scene.grid));
  return scene;
}

}  // namespace semfuse::fusion
