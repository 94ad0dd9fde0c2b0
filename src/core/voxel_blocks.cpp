#include "core/voxel_blocks.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace semfuse::core {

Grid VoxelLattice::box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  Grid g;
  g.origin_m = voxelCenter(lo);
  g.voxel_size_m = voxel_size_m;
  g.dims = hi - lo;
  return g;
}

Eigen::Vector3i VoxelLattice::offsetOf(const Grid& grid) const {
  if (std::abs(grid.voxel_size_m - voxel_size_m) > 1e-9 * voxel_size_m)
    throw std::invalid_argument("grid " + grid.describe() + " is not on the fusion lattice (voxel size " +
                                std::to_string(voxel_size_m) + " m)");
  const Eigen::Vector3d v = (grid.origin_m - origin_m) / voxel_size_m;
  const Eigen::Vector3d r = v.array().round();
  if (((v - r).array().abs() > 1e-6).any())
    throw std::invalid_argument("grid " + grid.describe() + " is not on the fusion lattice (origin off by a fraction of a voxel)");
  return r.cast<int>();
}

int32_t BlockIndex::insert(const Eigen::Vector3i& block) {
  if ((block.array() < -kCoordLimit).any() || (block.array() >= kCoordLimit).any())
    throw std::out_of_range("voxel block (" + std::to_string(block.x()) + ", " + std::to_string(block.y()) +
                            ", " + std::to_string(block.z()) + ") is beyond the lattice's range");
  const auto [it, inserted] = slots_.try_emplace(key(block), static_cast<int32_t>(coords_.size()));
  if (inserted) coords_.push_back(block);
  return it->second;
}

size_t BlockIndex::compactTail(size_t first, const std::vector<int32_t>& keep) {
  size_t k = 0;
  for (size_t slot = first; slot < coords_.size(); ++slot) {
    if (k < keep.size() && static_cast<size_t>(keep[k]) == slot) {
      const size_t to = first + k++;
      coords_[to] = coords_[slot];
      slots_[key(coords_[to])] = static_cast<int32_t>(to);
    } else {
      slots_.erase(key(coords_[slot]));
    }
  }
  coords_.resize(first + k);
  return coords_.size();
}

bool BlockIndex::voxelBounds(Eigen::Vector3i* lo, Eigen::Vector3i* hi) const {
  if (coords_.empty()) return false;
  Eigen::Vector3i bmin = coords_[0], bmax = coords_[0];
  for (const auto& c : coords_) {
    bmin = bmin.cwiseMin(c);
    bmax = bmax.cwiseMax(c);
  }
  *lo = bmin * kBlockSide;
  *hi = (bmax.array() + 1).matrix() * kBlockSide;
  return true;
}

}  // namespace semfuse::core
