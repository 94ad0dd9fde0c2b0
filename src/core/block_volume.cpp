#include "core/block_volume.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace semfuse::core {

namespace {

template <typename T>
std::unique_ptr<T[]> zeros(size_t n) {
  return std::make_unique<T[]>(n);  // value-initialised
}

}  // namespace

BlockVolume::BlockVolume(const VoxelLattice& lattice, int num_labels, float truncation_m,
                         float free_space_cost)
    : lattice_(lattice), num_labels_(num_labels), truncation_m_(truncation_m),
      free_space_cost_(free_space_cost) {
  if (!(lattice_.voxel_size_m > 0)) throw std::invalid_argument("BlockVolume: voxel size must be positive");
  if (num_labels_ < 2) throw std::invalid_argument("BlockVolume: need K >= 2 labels");
}

void BlockVolume::enableFeatures() {
  if (features_) return;
  features_ = true;
  for (auto& b : blocks_) {
    b.features = zeros<float>(size_t(kBlockVoxels) * kNumFeatures);
    b.ncc_count = zeros<uint32_t>(kBlockVoxels);
  }
}

int32_t BlockVolume::allocate(const Eigen::Vector3i& coords) {
  const int32_t slot = index_.insert(coords);
  if (static_cast<size_t>(slot) == blocks_.size()) {
    VoxelBlock b;
    b.count = zeros<uint32_t>(kBlockVoxels);
    if (features_) {
      b.features = zeros<float>(size_t(kBlockVoxels) * kNumFeatures);
      b.ncc_count = zeros<uint32_t>(kBlockVoxels);
    }
    blocks_.push_back(std::move(b));
  }
  return slot;
}

void BlockVolume::allocateSurface(int32_t slot) {
  VoxelBlock& b = block(slot);
  if (b.surface) return;
  const size_t n = size_t(kBlockVoxels) * (num_labels_ + 2);
  b.surface = zeros<float>(n);
  std::fill_n(b.surface.get(), kBlockVoxels, truncation_m_);
  surface_blocks_.n.fetch_add(1);
}

void BlockVolume::releaseUnused(size_t first) {
  std::vector<int32_t> keep;
  for (size_t s = first; s < blocks_.size(); ++s) {
    const uint32_t* c = blocks_[s].count.get();
    if (std::any_of(c, c + kBlockVoxels, [](uint32_t n) { return n > 0; })) keep.push_back(static_cast<int32_t>(s));
  }
  for (size_t k = 0; k < keep.size(); ++k)
    if (static_cast<size_t>(keep[k]) != first + k) blocks_[first + k] = std::move(blocks_[keep[k]]);
  // Dropped blocks were never observed, so none of them holds a surface tier (integration
  // attaches one only with a band observation).
  blocks_.resize(index_.compactTail(first, keep));
}

int64_t BlockVolume::observedVoxels() const {
  int64_t n = 0;
#pragma omp parallel for reduction(+ : n) schedule(static)
  for (int64_t s = 0; s < static_cast<int64_t>(blocks_.size()); ++s) {
    const uint32_t* c = blocks_[static_cast<size_t>(s)].count.get();
    for (int v = 0; v < kBlockVoxels; ++v) n += c[v] > 0;
  }
  return n;
}

uint64_t BlockVolume::bytes() const {
  return blocks_.size() * (countBytes() + (features_ ? featureBytes() : 0)) + numSurfaceBlocks() * surfaceBytes();
}

template <typename Fn>
void BlockVolume::forEachStoredVoxel(const Grid& grid, Fn&& fn) const {
  const Eigen::Vector3i offset = lattice_.offsetOf(grid);
  const Eigen::Vector3i hi = offset + grid.dims;
  const Eigen::Vector3i b0 = blockOf(offset);
  const Eigen::Vector3i b1 = blockOf((hi.array() - 1).matrix());
  const Eigen::Vector3i nb = b1 - b0 + Eigen::Vector3i::Ones();
  const int64_t total = int64_t(nb.x()) * nb.y() * nb.z();
#pragma omp parallel for schedule(dynamic, 16)
  for (int64_t n = 0; n < total; ++n) {
    const Eigen::Vector3i bc = b0 + Eigen::Vector3i(static_cast<int>(n % nb.x()), static_cast<int>((n / nb.x()) % nb.y()),
                                                    static_cast<int>(n / (int64_t(nb.x()) * nb.y())));
    const int32_t slot = index_.find(bc);
    if (slot == BlockIndex::kAbsent) continue;
    const VoxelBlock& b = block(slot);
    const Eigen::Vector3i lo = (bc * kBlockSide).cwiseMax(offset);
    const Eigen::Vector3i up = ((bc.array() + 1) * kBlockSide).matrix().cwiseMin(hi);
    for (int z = lo.z(); z < up.z(); ++z)
      for (int y = lo.y(); y < up.y(); ++y)
        for (int x = lo.x(); x < up.x(); ++x) {
          const int local = blockVoxelIndex(x - bc.x() * kBlockSide, y - bc.y() * kBlockSide, z - bc.z() * kBlockSide);
          fn(b, local, grid.index(x - offset.x(), y - offset.y(), z - offset.z()));
        }
  }
}

SemanticVolume BlockVolume::semantic(const Grid& grid) const {
  SemanticVolume out(grid, num_labels_);
  const int K = num_labels_;
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    const uint32_t n = b.count[local];
    out.count[idx] = n;
    if (n == 0) return;
    float* f = &out.data_term[idx * K];
    float band = 0;
    if (b.surface) {
      band = b.surface[VoxelBlock::kBand + local];
      for (int l = 0; l < K - 1; ++l) f[l] = b.surface[VoxelBlock::classSum(local, l)];
    }
    f[K - 1] = -free_space_cost_ * (static_cast<float>(n) - band);
  });
  return out;
}

TsdfVolume BlockVolume::tsdf(const Grid& grid) const {
  TsdfVolume out(grid, truncation_m_);
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    if (!b.surface) return;
    out.tsdf[idx] = b.surface[VoxelBlock::kTsdf + local];
    out.weight[idx] = b.surface[VoxelBlock::kWeight + local];
  });
  return out;
}

FeatureVolume BlockVolume::features(const Grid& grid) const {
  if (!features_) throw std::invalid_argument("BlockVolume::features: features were not enabled");
  FeatureVolume out(grid);
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    out.count[idx] = b.count[local];
    out.ncc_count[idx] = b.ncc_count[local];
    std::copy_n(&b.features[size_t(local) * kNumFeatures], kNumFeatures, &out.sum[idx * kNumFeatures]);
  });
  return out;
}

std::vector<uint32_t> BlockVolume::count(const Grid& grid) const {
  std::vector<uint32_t> out(static_cast<size_t>(grid.numVoxels()));
  count(grid, out.data());
  return out;
}

void BlockVolume::count(const Grid& grid, uint32_t* out) const {
  std::fill(out, out + grid.numVoxels(), 0u);
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) { out[idx] = b.count[local]; });
}

void BlockVolume::tsdfArray(const Grid& grid, bool weight, float* out) const {
  // Unobserved voxels as in TsdfVolume: at the truncation, weight 0.
  std::fill(out, out + grid.numVoxels(), weight ? 0.f : truncation_m_);
  const int offset = weight ? VoxelBlock::kWeight : VoxelBlock::kTsdf;
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    if (b.surface) out[idx] = b.surface[offset + local];
  });
}

void BlockVolume::addMeanDataTerm(const Grid& grid, float* sum, uint8_t* observers) const {
  const int K = num_labels_;
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    const uint32_t n = b.count[local];
    if (n == 0) return;
    // The same float operations as semantic(grid) followed by the dense uniformDataTerm, so
    // that both give the same bits.
    const float inv = 1.f / static_cast<float>(n);
    float* f = sum + idx * K;
    float band = 0;
    if (b.surface) {
      band = b.surface[VoxelBlock::kBand + local];
      // The multiply-add spelled out (as in the dense loop): left to the compiler's
      // contraction, the two loops need not round alike.
      for (int l = 0; l < K - 1; ++l) f[l] = std::fma(b.surface[VoxelBlock::classSum(local, l)], inv, f[l]);
    }
    f[K - 1] += -free_space_cost_ * (static_cast<float>(n) - band) * inv;
    if (observers) ++observers[idx];
  });
}

void BlockVolume::markObserved(const Grid& grid, uint8_t* observed) const {
  forEachStoredVoxel(grid, [&](const VoxelBlock& b, int local, int64_t idx) {
    if (b.count[local] > 0) observed[idx] = 1;
  });
}

bool BlockVolume::allocatedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  if ((hi.array() <= lo.array()).any()) return false;
  const Eigen::Vector3i b0 = blockOf(lo), b1 = blockOf((hi.array() - 1).matrix());
  const Eigen::Vector3i nb = b1 - b0 + Eigen::Vector3i::Ones();
  // Probe the box's block positions, or scan the blocks when there are fewer of them.
  if (int64_t(nb.x()) * nb.y() * nb.z() > static_cast<int64_t>(blocks_.size())) {
    for (size_t s = 0; s < index_.size(); ++s) {
      const Eigen::Vector3i& c = index_.coords(static_cast<int32_t>(s));
      if ((c.array() >= b0.array()).all() && (c.array() <= b1.array()).all()) return true;
    }
    return false;
  }
  for (int z = b0.z(); z <= b1.z(); ++z)
    for (int y = b0.y(); y <= b1.y(); ++y)
      for (int x = b0.x(); x <= b1.x(); ++x)
        if (index_.find({x, y, z}) != BlockIndex::kAbsent) return true;
  return false;
}

}  // namespace semfuse::core
