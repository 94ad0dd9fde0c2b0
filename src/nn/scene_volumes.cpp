#include "nn/scene_volumes.h"

#include "core/error.h"
#include "core/feature_volume.h"
#include "fusion/dataset_fusion.h"
#include "fusion/scene_bounds.h"
#include "io/npz.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace semfuse::nn {

namespace {

// Bump when the fusion or feature definitions change, so stale caches are recomputed.
constexpr int kCacheVersion = 1;

std::string cacheKey(const SceneFusionSettings& s) {
  std::ostringstream key;
  key << "v" << kCacheVersion << "-vs" << s.voxel_size_m << "-b" << s.band_voxels
      << (s.features ? "-f" : "");
  return key.str();
}

std::vector<double> gridValues(const core::Grid& g) {
  return {g.origin_m.x(), g.origin_m.y(), g.origin_m.z(), g.voxel_size_m,
          double(g.dims.x()), double(g.dims.y()), double(g.dims.z())};
}

/// The cached volumes of one sensor, if the file exists and was made on `grid`.
std::optional<SensorVolumes> readCache(const std::string& path, const core::Grid& grid,
                                       const std::string& name, int K, bool features) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  try {
    const auto arrays = io::readNpz(path);
    if (arrays.at("grid").as<double>() != gridValues(grid)) return std::nullopt;
    SensorVolumes v;
    v.name = name;
    v.data_term = arrays.at("data_term").as<float>();
    v.count = arrays.at("count").as<float>();
    if (features) v.features = arrays.at("features").as<float>();
    const size_t n = static_cast<size_t>(grid.numVoxels());
    if (v.count.size() != n || v.data_term.size() != n * K ||
        (features && v.features.size() != n * core::kNumFeatures))
      return std::nullopt;
    return v;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: ignoring unreadable cache %s (%s)\n", path.c_str(), e.what());
    return std::nullopt;
  }
}

void writeCache(const std::string& path, const core::Grid& grid, const SensorVolumes& v, int K) {
  const auto nz = int64_t(grid.dims.z()), ny = int64_t(grid.dims.y()), nx = int64_t(grid.dims.x());
  io::NpzWriter w;
  w.add("grid", {7}, gridValues(grid));
  w.add("data_term", {nz, ny, nx, K}, v.data_term);
  w.add("count", {nz, ny, nx}, v.count);
  if (!v.features.empty()) w.add("features", {nz, ny, nx, core::kNumFeatures}, v.features);
  w.write(path);
}

SensorVolumes zeroVolumes(const std::string& name, const core::Grid& grid, int K, bool features) {
  const size_t n = static_cast<size_t>(grid.numVoxels());
  SensorVolumes v;
  v.name = name;
  v.data_term.assign(n * K, 0.f);
  v.count.assign(n, 0.f);
  if (features) v.features.assign(n * core::kNumFeatures, 0.f);
  return v;
}

SensorVolumes extract(const fusion::MultiSensorFuser& fuser, size_t s) {
  SensorVolumes v;
  v.name = fuser.sensorName(s);
  v.data_term = fuser.semantic(s).normalisedDataTerm();
  const auto& count = fuser.semantic(s).count;
  v.count.assign(count.begin(), count.end());
  if (fuser.featuresEnabled()) v.features = fuser.features(s).features();
  return v;
}

}  // namespace

int SceneVolumes::findSensor(const std::string& name) const {
  for (size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i].name == name) return static_cast<int>(i);
  return -1;
}

void SceneVolumes::validate() const {
  const size_t n = static_cast<size_t>(grid.numVoxels());
  const size_t K = static_cast<size_t>(numLabels());
  for (const auto& s : sensors) {
    SEMFUSE_CHECK(s.data_term.size() == n * K && s.count.size() == n,
                  "scene volumes: sensor '" + s.name + "' does not match the grid");
    SEMFUSE_CHECK(s.features.empty() || s.features.size() == n * core::kNumFeatures,
                  "scene volumes: features of sensor '" + s.name + "' do not match the grid");
  }
  if (ground_truth)
    SEMFUSE_CHECK(ground_truth->labels.size() == n, "scene volumes: ground truth does not match the grid");
}

SceneVolumes sceneVolumesFromFuser(const fusion::MultiSensorFuser& fuser,
                                   const std::vector<std::string>& classes) {
  SceneVolumes scene;
  scene.grid = fuser.grid();
  scene.classes = classes;
  for (size_t s = 0; s < fuser.numSensors(); ++s) scene.sensors.push_back(extract(fuser, s));
  return scene;
}

SceneVolumes fuseScene(const core::Dataset& dataset, const std::vector<std::string>& sensors,
                       const SceneFusionSettings& settings, const std::string& cache_dir,
                       const SceneProgressFn& progress) {
  SEMFUSE_CHECK(!sensors.empty(), "fuseScene: no sensors");
  std::vector<const core::SensorStream*> streams, with_frames;
  for (const auto& name : sensors) {
    streams.push_back(&dataset.sensor(name));  // throws, listing the available sensors
    if (streams.back()->size() > 0) with_frames.push_back(streams.back());
  }
  if (with_frames.empty())
    throw std::invalid_argument("dataset '" + dataset.root + "': none of the sensors has frames");

  SceneVolumes scene;
  scene.classes = dataset.classes;
  const int K = scene.numLabels();
  const bool gt_grid = dataset.ground_truth &&
                       std::abs(dataset.ground_truth->grid.voxel_size_m - settings.voxel_size_m) <
                           1e-9 * settings.voxel_size_m;
  if (gt_grid) {
    scene.grid = dataset.ground_truth->grid;
    scene.ground_truth = dataset.ground_truth;
  } else {
    std::pair<Eigen::Vector3d, Eigen::Vector3d> bounds;
    if (dataset.bounds_m) {
      bounds = *dataset.bounds_m;
    } else {
      if (progress) progress("bounds", 0, 1);
      fusion::BoundsOptions bo;
      bo.margin_m = 2 * settings.band_voxels * settings.voxel_size_m;
      bounds = fusion::estimateSceneBounds(with_frames, bo);
    }
    scene.grid = core::Grid::fromBounds(bounds.first, bounds.second, settings.voxel_size_m);
  }

  if (!cache_dir.empty()) std::filesystem::create_directories(cache_dir);
  for (size_t i = 0; i < sensors.size(); ++i) {
    const std::string& name = sensors[i];
    if (streams[i]->size() == 0) {
      std::fprintf(stderr, "warning: sensor '%s' of %s has no frames; its data term is empty\n",
                   name.c_str(), dataset.root.c_str());
      scene.sensors.push_back(zeroVolumes(name, scene.grid, K, settings.features));
      continue;
    }
    const std::string cache_path =
        cache_dir.empty() ? "" : cache_dir + "/" + name + "-" + cacheKey(settings) + ".npz";
    if (!cache_path.empty()) {
      if (auto cached = readCache(cache_path, scene.grid, name, K, settings.features)) {
        scene.sensors.push_back(std::move(*cached));
        continue;
      }
    }
    fusion::DatasetFusionOptions fo;
    fo.sensors = {name};
    fo.grid = scene.grid;
    fo.integrator.band_voxels = settings.band_voxels;
    fo.features = settings.features;
    const fusion::DatasetFusion fused = fusion::fuseDataset(dataset, fo, progress);
    scene.sensors.push_back(extract(*fused.fuser, 0));
    if (!cache_path.empty()) writeCache(cache_path, scene.grid, scene.sensors.back(), K);
  }
  scene.validate();
  return scene;
}

}  // namespace semfuse::nn
