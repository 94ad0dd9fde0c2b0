#pragma once
/// @file Which 8³ blocks of a grid one depth frame can update: skipped when their image
/// footprint misses the image or the valid depth range under it cannot bring a voxel into the
/// band (or, when free space matters, in front of it). A block is not tested again part by
/// part: halving it into 4³ sub-blocks culled fewer voxels than the tests cost (integration
/// 10–20 % faster without them, the same updates).

#include "core/camera.h"
#include "core/grid.h"
#include "core/voxel_blocks.h"
#include "core/pose.h"
#include "fusion/internal/depth_tiles.h"

#include <Eigen/Core>

#include <memory>

namespace semfuse::fusion::internal {

/// A grid whose voxel centres are the lattice's: the culler reads only centres, so it serves
/// blocks anywhere on the lattice.
inline core::Grid latticeGrid(const core::VoxelLattice& lattice) {
  core::Grid g;
  g.origin_m = lattice.origin_m;
  g.voxel_size_m = lattice.voxel_size_m;
  return g;
}

class BlockCuller {
 public:
  static constexpr int kBlock = 8;

  /// What a frame can do to a box of voxels, conservatively.
  struct Reach {
    bool band = false;  ///< some voxel may fall into the band
    bool free = false;  ///< some voxel may lie in front of the band (free space)
    /// Every voxel projects into the image (with a pixel of slack), past the near limit.
    bool in_view = false;
  };

  /// How the voxels of a box that may be updated are: projected and tested one by one
  /// (kProject); or each free space if its pixel holds valid depth, since none can reach the
  /// band (kFrontOfBand: Reach::in_view without Reach::band).
  enum class Update { kProject, kFrontOfBand };

  /// `grid` gives the voxel centres (any integer voxel coordinates, so a grid with the fusion
  /// lattice's origin serves blocks anywhere) and, for visitBlock, the dims.
  /// `need_free`: voxels in front of the band are updates too (the semantic data term).
  BlockCuller(const core::Grid& grid, const core::DepthImage& depth_m,
              const core::PinholeIntrinsics& K, const core::RigidTransform& T_camera_world,
              float band_m, float min_depth_m, float max_depth_m, bool need_free);
  /// The same with the frame's tiles built already (DepthTiles of its depth, depth limits
  /// [min_depth_m, max depth]).
  BlockCuller(const core::Grid& grid, std::shared_ptr<const DepthTiles> tiles, const core::PinholeIntrinsics& K,
              const core::RigidTransform& T_camera_world, float band_m, float min_depth_m, bool need_free);

  int64_t numBlocks() const { return int64_t(nb_.x()) * nb_.y() * nb_.z(); }
  /// The largest valid depth of the frame (0 without any).
  float farthestDepth() const { return tiles_->farthest(); }

  /// Calls visit(lo, hi, update) for block `b` of the grid, [lo, hi), when the frame may update
  /// it (update: an Update) and returns true; else visits nothing and returns false. Thread-safe.
  template <typename Visit>
  bool visitBlock(int64_t b, Visit&& visit) const {
    const Eigen::Vector3i bc(static_cast<int>(b % nb_.x()), static_cast<int>((b / nb_.x()) % nb_.y()),
                             static_cast<int>(b / (int64_t(nb_.x()) * nb_.y())));
    const Eigen::Vector3i lo = bc * kBlock;
    const Eigen::Vector3i hi = (lo.array() + kBlock).min(grid_.dims.array());
    const Reach r = reach(lo, hi);
    if (!(r.band || (need_free_ && r.free))) return false;
    visit(lo, hi, update(r));
    return true;
  }

  Reach reach(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;
  bool mayUpdate(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
    const Reach r = reach(lo, hi);
    return r.band || (need_free_ && r.free);
  }
  /// How a box of that reach is updated (free space counts only with need_free).
  Update update(const Reach& r) const {
    return need_free_ && !r.band ? Update::kFrontOfBand : Update::kProject;
  }

  /// The frame's depth tiles.
  const DepthTiles& tiles() const { return *tiles_; }

 private:

  core::Grid grid_;
  core::PinholeIntrinsics K_;
  double T_[12];
  std::shared_ptr<const DepthTiles> tiles_;
  Eigen::Vector3i nb_;
  double band_, min_depth_;
  bool need_free_;
};

}  // namespace semfuse::fusion::internal
