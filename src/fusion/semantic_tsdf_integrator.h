#pragma once
/// @file Projective integration of one depth frame into a sensor's semantic data term and
/// classic TSDF (docs/method.md §3).

#include "core/block_volume.h"
#include "core/camera.h"
#include "core/frame.h"
#include "core/semantic_volume.h"
#include "core/tsdf_volume.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace semfuse::fusion {

struct IntegratorOptions {
  /// Band half-width δ in voxels: the data term and the TSDF are updated where |sd| ≤ δ.
  double band_voxels = 2.0;
  /// Cost added to the free-space label (negated: evidence for free) where sd > δ.
  float free_space_cost = 0.5f;
  /// Depth measurements outside [min_depth_m, max_depth_m] are ignored (max 0 = no limit).
  double min_depth_m = 0.05;
  double max_depth_m = 0;
  /// Free space carves the TSDF: a voxel of a block holding a surface (core::VoxelBlock's
  /// surface tier) that a frame sees in front of the band takes the truncated +δ into its TSDF
  /// average — the rule of KinectFusion, and of Open3D within its allocated blocks — so that
  /// later views remove surfaces left by earlier ones and grazing views close zero crossings.
  /// The semantic data term keeps its own rule either way. On by default, as measured against
  /// the truth (docs/benchmarks.md: F-score at one voxel 0.954 → 0.964). Voxel blocks only:
  /// dense integration of both a semantic volume and a TSDF needs it off (it throws otherwise).
  bool carve_free_space = true;
};

/// A box [lo, hi) of lattice voxels.
struct VoxelBox {
  Eigen::Vector3i lo, hi;
};

namespace internal {
class BlockCuller;
}

/// The blocks one frame may update, found by the conservative culling
/// (SemanticTsdfIntegrator::cull) before any is allocated. They depend on the frame and the
/// lattice alone, not on what a volume holds, so that the threads decoding frames find them
/// beside the integration instead of on its serial path.
struct FrameCulling {
  struct Block {
    Eigen::Vector3i coords;  ///< lattice block coordinates
    bool band;               ///< some voxel may fall into the band (the block needs a surface tier)
    bool in_front;           ///< FrameBlocks::in_front
  };
  std::vector<Block> blocks;  ///< in allocation order (independent of the thread count)
  core::VoxelLattice lattice;
  int num_labels = 0;
  /// The frame's culling test, built once for allocation, integration and features.
  std::shared_ptr<const internal::BlockCuller> culler;
};

/// The blocks of a BlockVolume one frame may update (SemanticTsdfIntegrator::allocate).
struct FrameBlocks {
  std::vector<int32_t> slots;  ///< every block to visit, allocated
  /// Per slot: the block is certainly in front of the band (free space, or depth
  /// missing), so integration reads only its voxels' pixels' validity, not their depth.
  std::vector<uint8_t> in_front;
  size_t first_new = 0;        ///< slots from here on were allocated for this frame
  /// The frame's culling test, built once for allocation, integration and features.
  std::shared_ptr<const internal::BlockCuller> culler;
};

struct IntegrationStats {
  int64_t blocks_total = 0;      ///< 8³ blocks in the grid (blocks allocated for the frame)
  int64_t blocks_processed = 0;  ///< blocks that survived frustum and depth-range culling
  int64_t voxels_visited = 0;    ///< voxels projected (those of the blocks kept by culling)
  int64_t voxels_updated = 0;    ///< voxels whose data term or TSDF changed
};

/// Integrates frames voxel by voxel: each voxel centre is projected into the depth image
/// (nearest pixel), sd = D − z (positive in front of the surface). Within the band
/// |sd| ≤ δ: f[l] += p_l · sd/δ for every non-free label l (p from the frame's label image
/// (one-hot), its probability map, or uniform when it has neither) and the TSDF takes the
/// Curless–Levoy running average of sd with weight 1; in front of the band (sd > δ):
/// f[free] −= free_space_cost; behind it nothing. Every update counts one observation.
///
/// The grid is visited in 8³ blocks; a block is skipped when its projection misses the image
/// or when the valid depth range under its footprint (from an 8×8-pixel min/max tile map)
/// cannot bring any of its voxels into the band (or, with a semantic volume, in front of it).
/// Parallel over blocks (OpenMP); no allocation inside the loop. Results do not depend on the
/// thread count.
class SemanticTsdfIntegrator {
 public:
  explicit SemanticTsdfIntegrator(const IntegratorOptions& options = {});

  /// Integrates `frame` (camera-to-world pose, depth in metres) seen through `intrinsics`.
  /// Either output may be null (a null `semantic` gives plain TSDF fusion, which skips free
  /// space entirely). Outputs must share one grid. Throws std::invalid_argument when the depth
  /// size does not match the intrinsics, the volumes' grids differ, or a label exceeds K−2.
  IntegrationStats integrate(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                             core::SemanticVolume* semantic, core::TsdfVolume* tsdf) const;

  /// Sparse fusion, step 1: allocates in `volume` every block the frame may update (band or
  /// free space, by the same conservative culling); nothing outside `crop` when given. Throws
  /// std::invalid_argument naming the memory held when the new blocks (with surface tiers
  /// wherever the band may reach) might not fit in the available memory. The same as
  /// allocate(cull(…), volume).
  FrameBlocks allocate(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                       core::BlockVolume* volume, const VoxelBox* crop = nullptr) const;
  /// Step 1a, thread-safe: the blocks of `lattice` (a volume of `num_labels` labels) the frame
  /// may update, nothing outside `crop` when given; checks the frame as allocate() does.
  /// `parallel`: spread the test over the OpenMP threads (false inside threads of one's own,
  /// which would each start a team of their own).
  FrameCulling cull(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                    const core::VoxelLattice& lattice, int num_labels, const VoxelBox* crop = nullptr,
                    bool parallel = true) const;
  /// Step 1b: allocates the blocks of `culling` in `volume` (of the culling's lattice and
  /// labels), with allocate()'s memory check.
  FrameBlocks allocate(const FrameCulling& culling, core::BlockVolume* volume) const;
  /// Step 2: the same updates as the dense integrate(), into the blocks `blocks`, giving a
  /// block its surface tier when a band voxel first lands in it (then
  /// BlockVolume::releaseUnused drops the blocks the frame did not touch).
  IntegrationStats integrate(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
                             core::BlockVolume* volume, const FrameBlocks& blocks,
                             const VoxelBox* crop = nullptr) const;
  /// Step 2 for consecutive frames at once (at most kMaxFrameBatch, each allocated in order
  /// before any is integrated), block by block: a block takes its frames in order while it is
  /// in cache. Frame by frame, the next frame's blocks evict a block before it is touched
  /// again, and the voxel updates wait on memory. The same results as integrating the frames
  /// one by one, for any thread count.
  static constexpr size_t kMaxFrameBatch = 32;
  IntegrationStats integrate(const std::vector<const core::Frame*>& frames, const core::PinholeIntrinsics& intrinsics,
                             core::BlockVolume* volume, const std::vector<const FrameBlocks*>& blocks,
                             const VoxelBox* crop = nullptr) const;

  const IntegratorOptions& options() const { return options_; }
  double bandMetres(double voxel_size_m) const { return options_.band_voxels * voxel_size_m; }

 private:
  IntegratorOptions options_;
};

}  // namespace semfuse::fusion
