#include "pipeline/model_input.h"

#include "core/error.h"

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

core::SceneVolumes fuseModelInput(const core::Dataset& dataset,
                                  const std::vector<std::string>& sensors,
                                  const ModelInputSettings& settings, const std::string& cache_dir,
                                  const fusion::ProgressFn& progress) {
  SEMFUSE_CHECK(!sensors.empty(), "fuseModelInput: no sensors");
  std::vector<const core::SensorStream*> streams, with_frames;
  for (const auto& name : sensors) {
    streams.push_back(&dataset.sensor(name));  // throws, listing the available sensors
    if (streams.back()->size() > 0) with_frames.push_back(streams.back());
  }
  if (with_frames.empty())
    throw std::invalid_argument("dataset '" + dataset.root + "': none of the sensors has frames");

  fusion::DatasetFusionOptions options;
  options.voxel_size_m = settings.voxel_size_m;
  options.integrator.band_voxels = settings.band_voxels;
  options.features = settings.features;
  options.frame_step = settings.frame_step;
  options.split_views = settings.split_views;
  options.grid = fusion::chooseSceneGrid(dataset, options).grid;

  core::SceneVolumes scene;
  scene.labels = dataset.labels;
  const int K = scene.labels.numLabels();
  if (!options.grid) {
    // Unbounded: the grid is what the sensors observe together, known only once they are all
    // fused (so no cache, which is keyed by the grid).
    for (const auto* s : with_frames) options.sensors.push_back(s->info().name);
    const fusion::DatasetFusion fused = fusion::fuseDataset(dataset, options, progress);
    const core::SceneVolumes all = fusion::sceneVolumes(*fused.fuser, scene.labels);
    scene.grid = all.grid;
    for (const auto& name : sensors) {
      const int i = all.findSensor(name);
      if (i >= 0) {
        scene.sensors.push_back(all.sensors[static_cast<size_t>(i)]);
      } else {
        std::fprintf(stderr, "warning: sensor '%s' of %s has no frames; its data term is empty\n", name.c_str(),
                     dataset.root.c_str());
        scene.sensors.push_back(core::SensorVolumes::unobserved(name, scene.grid, K, settings.features));
      }
    }
    scene.validate();
    return scene;
  }
  scene.grid = *options.grid;
  if (dataset.ground_truth && dataset.ground_truth->grid == scene.grid) scene.ground_truth = dataset.ground_truth;

  // Slots in the caller's order: cached or frameless sensors now, the others after fusing.
  std::vector<std::optional<core::SensorVolumes>> slots(sensors.size());
  for (size_t i = 0; i < sensors.size(); ++i) {
    if (streams[i]->size() == 0) {
      std::fprintf(stderr, "warning: sensor '%s' of %s has no frames; its data term is empty\n",
                   sensors[i].c_str(), dataset.root.c_str());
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
