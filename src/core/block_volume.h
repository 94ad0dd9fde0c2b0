#pragma once
/// @file One sensor's fused volumes — semantic data term, count, TSDF, features — stored sparsely
/// in 8³ voxel blocks (docs/method.md §3), and the dense boxes the rest of the pipeline reads.

#include "core/feature_volume.h"
#include "core/semantic_volume.h"
#include "core/tsdf_volume.h"
#include "core/voxel_blocks.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace semfuse::core {

/// The storage of one allocated block, in tiers so that the large free-space interior of a scene
/// costs 4 bytes per voxel:
/// * `count`, always: the observations n_s of each voxel (band and free space);
/// * `surface`, once the band reached the block: per voxel the TSDF, its weight, the band
///   observations and the K − 1 class sums of the data term, laid out as [tsdf × 512,
///   weight × 512, band × 512, classes × (K − 1) × 512, voxel fastest] — class-major, so that
///   the band voxels of a row that share a label update one cache line;
/// * `features` and `ncc_count`, with features: the FeatureVolume sums of every voxel.
/// The free-space channel of the data term is not stored: every observation is either in the
/// band or in front of it (where it adds −free_space_cost to the free channel), so that channel
/// is −free_space_cost · (count − band), exactly. (The TSDF weight equals the band observations
/// unless free space carves the TSDF, IntegratorOptions::carve_free_space.)
struct VoxelBlock {
  static constexpr int kTsdf = 0, kWeight = kBlockVoxels, kBand = 2 * kBlockVoxels, kClasses = 3 * kBlockVoxels;
  /// Where class sum `label` of block voxel `local` is in `surface`.
  static constexpr size_t classSum(int local, int label) {
    return size_t(kClasses) + size_t(label) * kBlockVoxels + size_t(local);
  }
  std::unique_ptr<uint32_t[]> count;
  std::unique_ptr<float[]> surface;
  std::unique_ptr<float[]> features;
  std::unique_ptr<uint32_t[]> ncc_count;
};

class BlockVolume {
 public:
  /// `truncation_m`: the TSDF value of unobserved voxels (the band in metres).
  BlockVolume(const VoxelLattice& lattice, int num_labels, float truncation_m, float free_space_cost);

  const VoxelLattice& lattice() const { return lattice_; }
  int numLabels() const { return num_labels_; }
  float truncation() const { return truncation_m_; }
  float freeSpaceCost() const { return free_space_cost_; }
  bool hasFeatures() const { return features_; }
  /// Allocate feature storage for every block from now on (existing blocks included).
  void enableFeatures();

  const BlockIndex& index() const { return index_; }
  size_t numBlocks() const { return blocks_.size(); }
  size_t numSurfaceBlocks() const { return surface_blocks_.n.load(); }
  VoxelBlock& block(int32_t slot) { return blocks_[static_cast<size_t>(slot)]; }
  const VoxelBlock& block(int32_t slot) const { return blocks_[static_cast<size_t>(slot)]; }

  /// The slot of `coords`, allocating the block (count, and features if enabled) when absent.
  int32_t allocate(const Eigen::Vector3i& coords);
  /// Gives block `slot` its surface tier if it has none. Threads may call it at once for
  /// distinct slots (integration attaches the tier where a band voxel first lands).
  void allocateSurface(int32_t slot);
  /// Drops the blocks appended since slot `first` whose voxels were never observed: what a
  /// frame's conservative allocation reserved but did not use.
  void releaseUnused(size_t first);

  /// Voxels observed at least once.
  int64_t observedVoxels() const;
  /// Bytes held by the blocks.
  uint64_t bytes() const;
  /// Bytes of one block's tiers.
  static uint64_t countBytes() { return kBlockVoxels * sizeof(uint32_t); }
  uint64_t surfaceBytes() const { return uint64_t(kBlockVoxels) * (num_labels_ + 2) * sizeof(float); }
  uint64_t featureBytes() const { return uint64_t(kBlockVoxels) * (kNumFeatures * sizeof(float) + sizeof(uint32_t)); }

  /// The voxel box [lo, hi) of the allocated blocks; false when nothing was observed.
  bool bounds(Eigen::Vector3i* lo, Eigen::Vector3i* hi) const { return index_.voxelBounds(lo, hi); }

  /// Dense copies of any box `grid` of the lattice (voxels outside every block are
  /// unobserved: count 0, TSDF at the truncation, weight 0). Throw std::invalid_argument when
  /// the grid is not on the lattice; features() also when features are not enabled.
  SemanticVolume semantic(const Grid& grid) const;
  TsdfVolume tsdf(const Grid& grid) const;
  FeatureVolume features(const Grid& grid) const;
  /// The observation counts alone (what semantic(grid).count holds).
  std::vector<uint32_t> count(const Grid& grid) const;
  /// The same into `out` (numVoxels), and one array of tsdf(grid) — `weight` false: the
  /// distances, true: the weights —, for callers that write a box's arrays one at a time.
  void count(const Grid& grid, uint32_t* out) const;
  void tsdfArray(const Grid& grid, bool weight, float* out) const;
  /// Adds the mean data term f_s / n_s (K values) of every voxel of `grid` this sensor
  /// observed to `sum` (numVoxels × K) and 1 to its entry of `observers` (numVoxels; may be
  /// null): the per-sensor step of the standard fusion, read from the blocks without the dense
  /// copy of the sums that semantic(grid) makes (for a room, hundreds of MB of fresh pages).
  void addMeanDataTerm(const Grid& grid, float* sum, uint8_t* observers) const;
  /// Sets the entries of `observed` (numVoxels) of the voxels of `grid` this sensor observed to 1.
  void markObserved(const Grid& grid, uint8_t* observed) const;
  /// Whether an allocated block overlaps the lattice voxel box [lo, hi) (every allocated block
  /// holds an observed voxel, releaseUnused).
  bool allocatedIn(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;

 private:
  /// Calls fn(block, block-local voxel index, dense index) for every voxel of `grid` that lies
  /// in an allocated block; parallel over the grid's z-slices.
  template <typename Fn>
  void forEachStoredVoxel(const Grid& grid, Fn&& fn) const;

  VoxelLattice lattice_;
  int num_labels_;
  float truncation_m_, free_space_cost_;
  bool features_ = false;
  BlockIndex index_;
  std::vector<VoxelBlock> blocks_;
  /// A counter that threads may increment at once; copies take its value.
  struct SharedCount {
    std::atomic<size_t> n{0};
    SharedCount() = default;
    SharedCount(const SharedCount& o) noexcept : n(o.n.load()) {}
    SharedCount& operator=(const SharedCount& o) noexcept {
      n.store(o.n.load());
      return *this;
    }
  };
  SharedCount surface_blocks_;
};

}  // namespace semfuse::core
