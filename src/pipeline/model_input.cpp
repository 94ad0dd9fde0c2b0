#include "pipeline/model_input.h"

#include "core/error.h"
#include "fusion/fused_scene_tiles.h"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <stdexcept>

namespace semfuse::pipeline {

io::SceneCacheKey sensorCacheKey(const ModelInputSettings& settings, const std::string& sensor) {
  io::SceneCacheKey key{settings.voxel_size_m, settings.band_voxels, settings.features, settings.frame_step};
  const auto it = std::find(settings.split_views.begin(), settings.split_views.end(), sensor);
  if (it != settings.split_views.end()) {
    key.view_part = static_cast<int>(it - settings.split_views.begin());
    key.view_parts = static_cast<int>(settings.split_views.size());
  }
  key.geometry_only = settings.geometry_only;
  return key;
}

fusion::SceneGrid modelInputGrid(const core::Dataset& dataset, const ModelInputSettings& settings) {
  fusion::DatasetFusionOptions options;
  options.voxel_size_m = settings.voxel_size_m;
  options.bounds_m = settings.bounds_m;
  return fusion::chooseSceneGrid(dataset, options);
}

namespace {

/// The model's sensors of `dataset` (unknown names throw, listing the available ones) and the
/// fusion options of `settings` on the grid chooseSceneGrid picks; throws when none of the
/// sensors has frames.
fusion::DatasetFusionOptions inputFusionOptions(const core::Dataset& dataset, const std::vector<std::string>& sensors,
                                                const ModelInputSettings& settings) {
  SEMFUSE_CHECK(!sensors.empty(), "fuseModelInput: no sensors");
  bool any_frames = false;
  for (const auto& name : sensors) any_frames |= dataset.sensor(name).size() > 0;
  if (!any_frames) throw std::invalid_argument("dataset '" + dataset.root + "': none of the sensors has frames");
  fusion::DatasetFusionOptions options;
  options.voxel_size_m = settings.voxel_size_m;
  options.integrator.band_voxels = settings.band_voxels;
  options.features = settings.features;
  options.frame_step = settings.frame_step;
  options.split_views = settings.split_views;
  options.grid = modelInputGrid(dataset, settings).grid;
  return options;
}

void warnNoFrames(const std::string& sensor, const core::Dataset& dataset) {
  std::fprintf(stderr, "warning: sensor '%s' of %s has no frames; its data term is empty\n", sensor.c_str(),
               dataset.root.c_str());
}

}  // namespace

std::unique_ptr<core::SceneTiles> fuseModelInputTiles(const core::Dataset& dataset,
                                                      const std::vector<std::string>& sensors,
                                                      const ModelInputSettings& settings,
                                                      const fusion::ProgressFn& progress) {
  fusion::DatasetFusionOptions options = inputFusionOptions(dataset, sensors, settings);
  for (const auto& name : sensors) {
    if (dataset.sensor(name).size() > 0)
      options.sensors.push_back(name);
    else
      warnNoFrames(name, dataset);
  }
  fusion::DatasetFusion fused = fusion::fuseDataset(dataset, options, progress);
  return std::make_unique<fusion::FusedSceneTiles>(std::move(fused.fuser), dataset.labels, sensors);
}

core::SceneVolumes fuseModelInput(const core::Dataset& dataset,
                                  const std::vector<std::string>& sensors,
                                  const ModelInputSettings& settings, const std::string& cache_dir,
                                  const fusion::ProgressFn& progress) {
  fusion::DatasetFusionOptions options = inputFusionOptions(dataset, sensors, settings);
  if (!options.grid) {
    // Unbounded: the grid is what the sensors observe together, known only once they are all
    // fused (so no cache, which is keyed by the grid).
    const auto tiles = fuseModelInputTiles(dataset, sensors, settings, progress);
    core::SceneVolumes scene = tiles->cut(Eigen::Vector3i::Zero(), tiles->grid().dims);
    scene.validate();
    return scene;
  }
  core::SceneVolumes scene;
  scene.labels = dataset.labels;
  const int K = scene.labels.numLabels();
  scene.grid = *options.grid;
  if (dataset.ground_truth && dataset.ground_truth->grid == scene.grid) scene.ground_truth = dataset.ground_truth;

  // Slots in the caller's order: cached or frameless sensors now, the others after fusing.
  std::vector<std::optional<core::SensorVolumes>> slots(sensors.size());
  for (size_t i = 0; i < sensors.size(); ++i) {
    if (dataset.sensor(sensors[i]).size() == 0) {
      warnNoFrames(sensors[i], dataset);
      slots[i] = core::SensorVolumes::unobserved(sensors[i], scene.grid, K, settings.features);
    } else if (!cache_dir.empty()) {
      slots[i] = io::readSensorCache(io::sceneCachePath(cache_dir, sensors[i], sensorCacheKey(settings, sensors[i])), scene.grid,
                                     sensors[i], K, settings.features);
    }
  }
  for (size_t i = 0; i < sensors.size(); ++i) {
    if (slots[i]) continue;
    // One sensor at a time: only its volumes are allocated besides the finished ones.
    options.sensors = {sensors[i]};
    const fusion::DatasetFusion fused = fusion::fuseDataset(dataset, options, progress);
    slots[i] = std::move(fusion::sceneVolumes(*fused.fuser, scene.labels).sensors.front());
    if (!cache_dir.empty())
      io::writeSensorCache(io::sceneCachePath(cache_dir, sensors[i], sensorCacheKey(settings, sensors[i])), scene.grid, *slots[i], K);
  }
  for (auto& slot : slots) scene.sensors.push_back(std::move(*slot));
  scene.validate();
  return scene;
}

}  // namespace semfuse::pipeline
