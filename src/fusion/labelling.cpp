#include "fusion/labelling.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace semfuse::fusion {

namespace {
void checkCompatible(const std::vector<const core::SemanticVolume*>& sensors, const char* fn) {
  if (sensors.empty()) throw std::invalid_argument(std::string(fn) + ": no sensors");
  for (const auto* s : sensors)
    if (!(s->grid == sensors[0]->grid) || s->num_labels != sensors[0]->num_labels)
      throw std::invalid_argument(std::string(fn) + ": sensors differ in grid or label count");
}
}  // namespace

std::vector<float> uniformDataTerm(const std::vector<const core::SemanticVolume*>& sensors) {
  checkCompatible(sensors, "uniformDataTerm");
  const int K = sensors[0]->num_labels;
  const int64_t n = sensors[0]->grid.numVoxels();
  std::vector<float> out(static_cast<size_t>(n) * K, 0.f);
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v) {
    int observers = 0;
    float* o = &out[v * K];
    for (const auto* s : sensors) {
      const uint32_t c = s->count[v];
      if (c == 0) continue;
      ++observers;
      const float inv = 1.f / static_cast<float>(c);
      // Spelled out as in BlockVolume::addMeanDataTerm, so that both round alike.
      for (int l = 0; l < K; ++l) o[l] = std::fma(s->data_term[v * K + l], inv, o[l]);
    }
    if (observers > 1)
      for (int l = 0; l < K; ++l) o[l] /= static_cast<float>(observers);
  }
  return out;
}

namespace {

/// uniformDataTerm into `out` (numVoxels × K); `observers` (numVoxels) receives how many
/// sensors observed each voxel.
void uniformDataTerm(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid, float* out,
                     uint8_t* observers) {
  if (sensors.empty()) throw std::invalid_argument("uniformDataTerm: no sensors");
  if (sensors.size() > 255) throw std::invalid_argument("uniformDataTerm: more than 255 sensors");
  const int K = sensors[0]->numLabels();
  for (const auto* s : sensors)
    if (s->numLabels() != K) throw std::invalid_argument("uniformDataTerm: sensors differ in label count");
  const int64_t n = grid.numVoxels();
  std::fill(out, out + n * K, 0.f);
  std::fill(observers, observers + n, uint8_t(0));
  for (const auto* s : sensors) s->addMeanDataTerm(grid, out, observers);
  if (sensors.size() > 1) {
#pragma omp parallel for schedule(static)
    for (int64_t v = 0; v < n; ++v)
      if (observers[v] > 1)
        for (int l = 0; l < K; ++l) out[v * K + l] /= static_cast<float>(observers[v]);
  }
}

}  // namespace

void uniformDataTermSlices(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid, int z0,
                           int nz, float* out) {
  const core::Grid box = grid.zSlab(z0, nz);
  std::vector<uint8_t> observers(static_cast<size_t>(box.numVoxels()));
  uniformDataTerm(sensors, box, out, observers.data());
}

std::vector<float> uniformDataTerm(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid,
                                   std::vector<uint8_t>* observed) {
  const int K = sensors.empty() ? 0 : sensors[0]->numLabels();
  const int64_t n = grid.numVoxels();
  std::vector<float> out(static_cast<size_t>(n) * K);
  std::vector<uint8_t> observers(static_cast<size_t>(n));
  uniformDataTerm(sensors, grid, out.data(), observers.data());
  if (observed) {
#pragma omp parallel for schedule(static)
    for (int64_t v = 0; v < n; ++v) observers[v] = observers[v] > 0;
    *observed = std::move(observers);
  }
  return out;
}

int uniformBestClass(const std::vector<const core::BlockVolume*>& sensors, const Eigen::Vector3i& voxel) {
  if (sensors.empty()) throw std::invalid_argument("uniformBestClass: no sensors");
  constexpr int kMaxLabels = 256;  // labels are bytes
  const int K = sensors[0]->numLabels();
  if (K > kMaxLabels) throw std::invalid_argument("uniformBestClass: more than 256 labels");
  const Eigen::Vector3i block = core::blockOf(voxel);
  const Eigen::Vector3i in = voxel - block * core::kBlockSide;
  const int local = core::blockVoxelIndex(in.x(), in.y(), in.z());
  float f[kMaxLabels] = {};  // the classes' costs
  int observers = 0;
  for (const core::BlockVolume* s : sensors) {
    const int32_t slot = s->index().find(block);
    if (slot == core::BlockIndex::kAbsent) continue;
    const core::VoxelBlock& b = s->block(slot);
    const uint32_t n = b.count[local];
    if (n == 0) continue;
    ++observers;
    if (!b.surface) continue;
    // The float operations of BlockVolume::addMeanDataTerm and uniformDataTerm, in their order.
    const float inv = 1.f / static_cast<float>(n);
    for (int l = 0; l < K - 1; ++l) f[l] = std::fma(b.surface[core::VoxelBlock::classSum(local, l)], inv, f[l]);
  }
  if (observers > 1)
    for (int l = 0; l < K - 1; ++l) f[l] /= static_cast<float>(observers);
  int best = 0;
  for (int l = 1; l < K - 1; ++l)
    if (f[l] < f[best]) best = l;
  return best;
}

std::vector<uint8_t> observedMask(const std::vector<const core::SemanticVolume*>& sensors) {
  checkCompatible(sensors, "observedMask");
  const int64_t n = sensors[0]->grid.numVoxels();
  std::vector<uint8_t> mask(static_cast<size_t>(n), 0);
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v)
    for (const auto* s : sensors)
      if (s->count[v] > 0) mask[v] = 1;
  return mask;
}

namespace {

/// argminLabels of `n` voxels: `observed` nonzero where a sensor saw the voxel.
void argminLabels(const float* data_term, int num_labels, const uint8_t* observed, int64_t n, uint8_t* labels) {
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v) {
    if (!observed[v]) continue;
    const float* f = &data_term[v * num_labels];
    int best = 0;
    for (int l = 1; l < num_labels; ++l)
      if (f[l] < f[best]) best = l;
    // In front of a surface (0 < sd ≤ δ) the observed class gets a positive cost and every
    // other label zero: no label has evidence for it, and the voxel is free space.
    labels[v] = static_cast<uint8_t>(f[best] < 0 ? best : num_labels - 1);
  }
}

}  // namespace

core::LabelVolume argminLabels(const std::vector<float>& data_term, int num_labels,
                               const core::Grid& grid, const std::vector<uint8_t>& observed) {
  const int64_t n = grid.numVoxels();
  if (static_cast<int64_t>(data_term.size()) != n * num_labels ||
      static_cast<int64_t>(observed.size()) != n)
    throw std::invalid_argument("argminLabels: data term or mask size does not match the grid");
  core::LabelVolume out(grid);
  argminLabels(data_term.data(), num_labels, observed.data(), n, out.labels.data());
  return out;
}

core::LabelVolume uniformArgminLabels(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid) {
  if (sensors.empty()) throw std::invalid_argument("uniformArgminLabels: no sensors");
  const int K = sensors[0]->numLabels();
  core::LabelVolume out(grid);
  const int64_t slice = int64_t(grid.dims.x()) * grid.dims.y();
  if (slice == 0) return out;
  // Slabs of about a quarter million voxels (K floats each: 12 MB for a 12-class data term),
  // one per thread at a time (each slab's own loops run serially inside the parallel one):
  // small enough that their buffers are a small part of a room's memory.
  const int slab = static_cast<int>(std::max<int64_t>(1, (int64_t(1) << 18) / slice));
  const int num_slabs = (grid.dims.z() + slab - 1) / slab;
#pragma omp parallel
  {
    std::vector<float> term;
    std::vector<uint8_t> observers;
#pragma omp for schedule(dynamic, 1)
    for (int b = 0; b < num_slabs; ++b) {
      const int z0 = b * slab, nz = std::min(slab, grid.dims.z() - z0);
      const core::Grid box = grid.zSlab(z0, nz);
      const int64_t n = box.numVoxels();
      term.resize(static_cast<size_t>(n) * K);
      observers.resize(static_cast<size_t>(n));
      uniformDataTerm(sensors, box, term.data(), observers.data());
      argminLabels(term.data(), K, observers.data(), n, out.labels.data() + z0 * slice);
    }
  }
  return out;
}

core::TsdfVolume weightedTsdf(const std::vector<const core::TsdfVolume*>& sensors) {
  SEMFUSE_CHECK(!sensors.empty(), "weightedTsdf: no sensors");
  core::TsdfVolume out(sensors[0]->grid, sensors[0]->truncation_m);
  const int64_t n = out.grid.numVoxels();
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < n; ++v) {
    double sum = 0, wsum = 0;
    for (const core::TsdfVolume* t : sensors) {
      sum += static_cast<double>(t->tsdf[v]) * t->weight[v];
      wsum += t->weight[v];
    }
    if (wsum > 0) {
      out.tsdf[v] = static_cast<float>(sum / wsum);
      out.weight[v] = static_cast<float>(wsum);
    }
  }
  return out;
}

}  // namespace semfuse::fusion
