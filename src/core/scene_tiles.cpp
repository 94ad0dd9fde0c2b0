#include "core/scene_tiles.h"

#include "core/error.h"
#include "core/feature_volume.h"
#include "core/memory.h"

#include <algorithm>

namespace semfuse::core {

namespace {

/// The box [lo, hi) of a dense per-voxel array of `channels` values on `g` (channel fastest),
/// zero outside `g`; empty stays empty.
std::vector<float> copyBox(const std::vector<float>& src, const Grid& g, size_t channels,
                           const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) {
  if (src.empty()) return {};
  const Eigen::Vector3i d = hi - lo;
  std::vector<float> out(size_t(d.x()) * d.y() * d.z() * channels, 0.f);
  const Eigen::Vector3i a = lo.cwiseMax(0), b = hi.cwiseMin(g.dims);
  if ((b.array() <= a.array()).any()) return out;
  const size_t row = size_t(b.x() - a.x()) * channels;
  for (int z = a.z(); z < b.z(); ++z)
    for (int y = a.y(); y < b.y(); ++y) {
      const float* from = src.data() + size_t(g.index(a.x(), y, z)) * channels;
      const size_t to = ((size_t(z - lo.z()) * d.y() + size_t(y - lo.y())) * d.x() + size_t(a.x() - lo.x())) * channels;
      std::copy(from, from + row, out.begin() + static_cast<std::ptrdiff_t>(to));
    }
  return out;
}

}  // namespace

SceneTiles::SceneTiles(const Grid& grid, LabelSet labels, std::vector<Sensor> sensors)
    : grid_(grid), labels_(std::move(labels)), sensors_(std::move(sensors)) {}

int SceneTiles::findSensor(const std::string& name) const {
  for (size_t i = 0; i < sensors_.size(); ++i)
    if (sensors_[i].name == name) return static_cast<int>(i);
  return -1;
}

SceneVolumes SceneTiles::cut(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  SEMFUSE_CHECK((hi.array() > lo.array()).all(), "SceneTiles::cut: empty box");
  const Eigen::Vector3i d = hi - lo;
  uint64_t per_voxel = 0;
  for (const auto& s : sensors_) per_voxel += 4 * (uint64_t(labels_.numLabels()) + 2 + (s.features ? kNumFeatures + 1 : 0));
  checkAllocation(uint64_t(d.x()) * d.y() * d.z() * per_voxel,
                  "the input volumes of a " + std::to_string(d.x()) + "×" + std::to_string(d.y()) + "×" +
                      std::to_string(d.z()) + " box of " + grid_.describe());
  SceneVolumes box;
  box.grid.voxel_size_m = grid_.voxel_size_m;
  box.grid.origin_m = grid_.voxelCenter(lo.x(), lo.y(), lo.z());
  box.grid.dims = hi - lo;
  box.labels = labels_;
  for (size_t s = 0; s < sensors_.size(); ++s) box.sensors.push_back(cutSensor(s, box.grid, lo, hi));
  if (transform_) transform_(box);
  return box;
}

std::vector<float> SceneTiles::totalCount() const {
  std::vector<float> total(static_cast<size_t>(grid_.numVoxels()), 0.f);
  for (size_t s = 0; s < sensors_.size(); ++s) {
    const std::vector<float> n = count(s);
    for (size_t v = 0; v < total.size(); ++v) total[v] += n[v];
  }
  return total;
}

DenseSceneTiles::DenseSceneTiles(const SceneVolumes& scene)
    : SceneTiles(scene.grid, scene.labels, [&] {
        std::vector<Sensor> sensors;
        for (const auto& s : scene.sensors) sensors.push_back({s.name, !s.features.empty()});
        return sensors;
      }()),
      scene_(scene) {}

bool DenseSceneTiles::observedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  const Grid& g = scene_.grid;
  const Eigen::Vector3i a = lo.cwiseMax(0), b = hi.cwiseMin(g.dims);
  for (const auto& s : scene_.sensors)
    for (int z = a.z(); z < b.z(); ++z)
      for (int y = a.y(); y < b.y(); ++y) {
        const auto row = s.count.begin() + g.index(a.x(), y, z);
        if (std::any_of(row, row + std::max(0, b.x() - a.x()), [](float n) { return n > 0; })) return true;
      }
  return false;
}

std::vector<float> DenseSceneTiles::count(size_t s) const { return scene_.sensors.at(s).count; }

SensorVolumes DenseSceneTiles::cutSensor(size_t s, const Grid& /*box*/, const Eigen::Vector3i& lo,
                                         const Eigen::Vector3i& hi) const {
  const SensorVolumes& v = scene_.sensors.at(s);
  const Grid& g = scene_.grid;
  SensorVolumes out;
  out.name = v.name;
  out.data_term = copyBox(v.data_term, g, static_cast<size_t>(scene_.labels.numLabels()), lo, hi);
  out.count = copyBox(v.count, g, 1, lo, hi);
  out.features = copyBox(v.features, g, kNumFeatures, lo, hi);
  out.mean_depth = copyBox(v.mean_depth, g, 1, lo, hi);
  out.weight = copyBox(v.weight, g, 1, lo, hi);
  return out;
}

}  // namespace semfuse::core
