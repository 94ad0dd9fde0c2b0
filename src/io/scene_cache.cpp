#include "io/scene_cache.h"

#include "core/error.h"
#include "core/feature_volume.h"
#include "io/npz.h"
#include "io/result_volumes.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace semfuse::io {

namespace {

// Bump when the fusion changes, so stale caches are recomputed; the features are versioned on
// their own, so that a new feature does not recompute the caches without features.
constexpr int kSceneCacheVersion = 1;
constexpr int kFeatureCacheVersion = 2;  // 2: features 13 (o) and 14 (z)

std::vector<double> gridValues(const core::Grid& g) {
  return {g.origin_m.x(), g.origin_m.y(), g.origin_m.z(), g.voxel_size_m,
          double(g.dims.x()), double(g.dims.y()), double(g.dims.z())};
}

}  // namespace

std::string SceneCacheKey::fileSuffix() const {
  std::ostringstream key;
  key << "v" << kSceneCacheVersion << "-vs" << voxel_size_m << "-b" << band_voxels
      << (features ? "-f" + std::to_string(kFeatureCacheVersion) : std::string());
  if (frame_step != 1) key << "-k" << frame_step;
  if (view_parts > 1) key << "-p" << view_part << "of" << view_parts;
  if (geometry_only) key << "-geo";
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

std::string sceneCropsPath(const std::string& cache_dir, const std::string& sensor,
                           const SceneCacheKey& key) {
  return cache_dir + "/" + sensor + "-" + key.fileSuffix() + ".crops.npy";
}

void writeSensorCrops(const std::string& path, const core::Grid& grid, const core::SensorVolumes& v,
                      int num_labels) {
  const size_t n = static_cast<size_t>(grid.numVoxels()), K = static_cast<size_t>(num_labels);
  const bool features = !v.features.empty();
  const size_t C = K + 1 + (features ? core::kNumFeatures : 0);
  std::vector<float> interleaved(n * C);
  for (size_t i = 0; i < n; ++i) {
    float* o = &interleaved[i * C];
    std::copy_n(&v.data_term[i * K], K, o);
    o[K] = v.count[i];
    if (features) std::copy_n(&v.features[i * core::kNumFeatures], core::kNumFeatures, o + K + 1);
  }
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  writeNpy(path, volumeShape(grid, static_cast<int>(C)), interleaved);
}

namespace {
std::vector<int64_t> cropsShape(const core::Grid& grid, int num_labels, bool features) {
  return volumeShape(grid, num_labels + 1 + (features ? core::kNumFeatures : 0));
}
}  // namespace

bool SensorCropReader::matches(const std::string& path, const core::Grid& grid, int num_labels, bool features) {
  if (!std::filesystem::exists(path)) return false;
  try {
    return MappedNpy(path).shape() == cropsShape(grid, num_labels, features);
  } catch (const core::IoError&) {
    return false;
  }
}

SensorCropReader::SensorCropReader(const std::string& path, const core::Grid& grid, int num_labels,
                                   bool features)
    : path_(path), grid_(grid), num_labels_(num_labels), features_(features) {
  if (MappedNpy(path).shape() != cropsShape(grid, num_labels, features))
    throw core::IoError(path, "crops file of another grid or channel count (stale cache: delete it)");
}

core::SensorVolumes SensorCropReader::read(const std::string& name, const Eigen::Vector3i& b,
                                           const Eigen::Vector3i& e) const {
  const size_t K = static_cast<size_t>(num_labels_);
  const size_t C = K + 1 + (features_ ? core::kNumFeatures : 0);
  const size_t n = static_cast<size_t>((e - b).prod());
  core::SensorVolumes v;
  v.name = name;
  v.data_term.resize(n * K);
  v.count.resize(n);
  if (features_) v.features.resize(n * core::kNumFeatures);
  const MappedNpy file(path_);
  if (file.shape() != cropsShape(grid_, num_labels_, features_))
    throw core::IoError(path_, "crops file changed while training (another run rewrote the cache?)");
  const float* data = file.data();
  size_t out = 0;
  for (int k = b.z(); k < e.z(); ++k)
    for (int j = b.y(); j < e.y(); ++j)
      for (int i = b.x(); i < e.x(); ++i, ++out) {
        const float* p = data + static_cast<size_t>(grid_.index(i, j, k)) * C;
        std::copy_n(p, K, &v.data_term[out * K]);
        v.count[out] = p[K];
        if (features_) std::copy_n(p + K + 1, core::kNumFeatures, &v.features[out * core::kNumFeatures]);
      }
  return v;
}

}  // namespace semfuse::io
