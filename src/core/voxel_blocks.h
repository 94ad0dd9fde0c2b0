#pragma once
/// @file Sparse voxel storage: 8³ blocks on an unbounded voxel lattice, found through a hash map
/// (docs/method.md §3). Fusion allocates blocks where frames put data, so a scene's extent is
/// never a parameter and memory follows the observed volume, not its bounding box.

#include "core/grid.h"

#include <Eigen/Core>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace semfuse::core {

constexpr int kBlockSide = 8;
constexpr int kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

/// The side of a block's tiles: the 4³ voxels the integration projects together.
constexpr int kBlockTileSide = 4;
constexpr int kBlockTileVoxels = kBlockTileSide * kBlockTileSide * kBlockTileSide;

/// Index of voxel (x, y, z) ∈ [0, 8)³ inside its block: tile by tile (the eight 4³ tiles x
/// fastest, then y, then z), and inside a tile x fastest, then y, then z. A tile's 64 voxels
/// are contiguous, so that the integration updates them as whole vectors.
inline int blockVoxelIndex(int x, int y, int z) {
  const int tile = (x >> 2) + 2 * ((y >> 2) + 2 * (z >> 2));
  return kBlockTileVoxels * tile + (x & 3) + kBlockTileSide * ((y & 3) + kBlockTileSide * (z & 3));
}

/// The block holding lattice voxel v (floor division, negative coordinates included).
inline Eigen::Vector3i blockOf(const Eigen::Vector3i& v) {
  const auto div = [](int a) { return a >= 0 ? a / kBlockSide : -((-a + kBlockSide - 1) / kBlockSide); };
  return {div(v.x()), div(v.y()), div(v.z())};
}

/// An unbounded voxel lattice: voxel v ∈ Z³ has its centre at origin_m + voxel_size_m·v, and
/// block b ∈ Z³ holds the voxels [8b, 8b + 8). A dense Grid with the same origin and voxel size
/// is a box of it with voxel (0, 0, 0) at lattice voxel 0.
struct VoxelLattice {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  double voxel_size_m = 0.05;

  Eigen::Vector3d voxelCenter(const Eigen::Vector3i& v) const {
    return origin_m + voxel_size_m * v.cast<double>();
  }
  /// The dense grid of the voxel box [lo, hi) (hi > lo on every axis).
  Grid box(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;
  /// Lattice voxel of a grid's voxel (0, 0, 0); throws std::invalid_argument when the grid's
  /// voxel size differs or its origin is not on the lattice (beyond 10⁻⁶ voxel).
  Eigen::Vector3i offsetOf(const Grid& grid) const;
};

/// Block coordinates → slots 0, 1, 2, … in insertion order; the tail can be dropped again
/// (blocks allocated for a frame that put nothing into them).
class BlockIndex {
 public:
  static constexpr int32_t kAbsent = -1;
  /// Block coordinates are limited to [−2²⁰, 2²⁰) on each axis (±168 km of 2 cm voxels).
  static constexpr int kCoordLimit = 1 << 20;

  int32_t find(const Eigen::Vector3i& block) const {
    const auto it = slots_.find(key(block));
    return it == slots_.end() ? kAbsent : it->second;
  }
  /// The block's slot, appending it when absent. Throws std::out_of_range beyond kCoordLimit.
  int32_t insert(const Eigen::Vector3i& block);
  const Eigen::Vector3i& coords(int32_t slot) const { return coords_[static_cast<size_t>(slot)]; }
  size_t size() const { return coords_.size(); }
  bool empty() const { return coords_.empty(); }

  /// Keeps the slots `keep` (ascending, all ≥ first) of the tail [first, size()) and drops the
  /// rest of it; kept slots move down to first, first + 1, … in order. Returns the new size.
  size_t compactTail(size_t first, const std::vector<int32_t>& keep);

  /// The voxel box [lo, hi) covering every block; false when there is none.
  bool voxelBounds(Eigen::Vector3i* lo, Eigen::Vector3i* hi) const;

 private:
  static uint64_t key(const Eigen::Vector3i& b) {
    const auto c = [](int v) { return static_cast<uint64_t>(v + kCoordLimit) & ((1u << 21) - 1); };
    return c(b.x()) | (c(b.y()) << 21) | (c(b.z()) << 42);
  }

  std::unordered_map<uint64_t, int32_t> slots_;
  std::vector<Eigen::Vector3i> coords_;
};

}  // namespace semfuse::core
