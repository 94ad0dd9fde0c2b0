#include "io/scene_cache.h"

#include "core/feature_volume.h"
#include "io/npz.h"
#include "io/result_volumes.h"

#include <cstdio>
#include <filesystem>
#include <sstream>

namespace semfuse::io {

namespace {

// Bump when the fusion or feature definitions change, so stale caches are recomputed.
constexpr int kSceneCacheVersion = 1;

std::vector<double> gridValues(const core::Grid& g) {
  return {g.origin_m.x(), g.origin_m.y(), g.origin_m.z(), g.voxel_size_m,
          double(g.dims.x()), double(g.dims.y()), double(g.dims.z())};
}

}  // namespace

std::string SceneCacheKey::fileSuffix() const {
  std::ostringstream key;
  key << "v" << kSceneCacheVersion << "-vs" << voxel_size_m << "-b" << band_voxels
      << (features ? "-f" : "");
  if (frame_step != 1) key << "-k" << frame_step;
  return key.str();
}

std::string sceneCachePath(const std::string& cache_dir, const std::string& sensor,
                           const SceneCacheKey& key) {
  return cache_dir + "/" + sensor + "-" + key.fileSuffix() + ".npz";
}

std::optional<core::SensorVolumes> readSensorCache(const std::string& path, const core::Grid& grid,
                                                   const std::string& name, int num_labels,
                                                   bool features) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  try {
    const auto arrays = readNpz(path);
    if (arrays.at("grid").as<double>() != gridValues(grid)) return std::nullopt;
    core::SensorVolumes v;
    v.name = name;
    v.data_term = arrays.at("data_term").as<float>();
    v.count = arrays.at("count").as<float>();
    if (features) v.features = arrays.at("features").as<float>();
    const size_t n = static_cast<size_t>(grid.numVoxels());
    if (v.count.size() != n || v.data_term.size() != n * static_cast<size_t>(num_labels) ||
        (features && v.features.size() != n * core::kNumFeatures))
      return std::nullopt;
    return v;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "warning: ignoring unreadable cache %s (%s)\n", path.c_str(), e.what());
    return std::nullopt;
  }
}

void writeSensorCache(const std::string& path, const core::Grid& grid,
                      const core::SensorVolumes& v, int num_labels) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  NpzWriter w;
  w.add("grid", {7}, gridValues(grid));
  w.add("data_term", volumeShape(grid, num_labels), v.data_term);
  w.add("count", volumeShape(grid), v.count);
  if (!v.features.empty()) w.add("features", volumeShape(grid, core::kNumFeatures), v.features);
  w.write(path);
}

}  // namespace semfuse::io
