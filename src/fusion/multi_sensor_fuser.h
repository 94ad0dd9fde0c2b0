#pragma once
/// @file The fusion facade: one semantic data term and one TSDF per sensor on a shared grid.

#include "core/feature_volume.h"
#include "core/label_volume.h"
#include "core/semantic_volume.h"
#include "core/sensor.h"
#include "core/tsdf_volume.h"
#include "fusion/feature_extractor.h"
#include "fusion/semantic_tsdf_integrator.h"

#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::fusion {

/// Owns the per-sensor volumes (docs/method.md §3) and integrates their frames. Sensors are fused
/// separately so that later stages can weigh them (learned confidences) or average them
/// (the "standard" baseline, standardDataTerm()). Storage is sparse (core::BlockVolume: 8³
/// blocks allocated where frames put data); the dense volumes the networks, metrics and files
/// take are cut from the blocks on grid().
class MultiSensorFuser {
 public:
  /// Unbounded: blocks are allocated wherever the frames reach, on `lattice`; grid() is the
  /// box of the allocated blocks.
  MultiSensorFuser(const core::VoxelLattice& lattice, int num_labels, std::vector<std::string> sensor_names,
                   const IntegratorOptions& options = {});
  /// Bounded: only the voxels of `grid` are fused (a crop; the lattice is the grid's), and
  /// grid() is `grid`.
  MultiSensorFuser(const core::Grid& grid, int num_labels, std::vector<std::string> sensor_names,
                   const IntegratorOptions& options = {});

  /// Also accumulate the 15 per-voxel sensor features (FeatureExtractor) from now on, in every
  /// allocated block (15 floats and a count per voxel and sensor).
  void enableFeatures();
  bool featuresEnabled() const { return features_; }

  /// Integrates one frame of sensor `sensor_index` (`stereo_baseline_m` > 0 for stereo frames,
  /// used by the NCC features). Throws std::invalid_argument when its new blocks do not fit in
  /// the available memory.
  IntegrationStats integrate(size_t sensor_index, const core::Frame& frame,
                             const core::PinholeIntrinsics& intrinsics,
                             double stereo_baseline_m = 0);
  /// Consecutive frames of one sensor (at most SemanticTsdfIntegrator::kMaxFrameBatch) at once,
  /// block by block: the same result as one by one, faster (the blocks stay in cache).
  IntegrationStats integrate(size_t sensor_index, const std::vector<const core::Frame*>& frames,
                             const core::PinholeIntrinsics& intrinsics, double stereo_baseline_m = 0);
  /// The frames integrateStream integrates at once.
  static constexpr size_t kFrameBatch = 4;
  /// The frames integrateStream decodes ahead of the batch it integrates (with the batch, the
  /// most it holds at once).
  static constexpr size_t kFramesAhead = 3 * kFrameBatch + 1;
  /// Loads and integrates frames first, first + k, first + 2k, … before `end` of `stream`
  /// (k = frame_step ≥ 1; end clamped to the stream's size); `progress(done, total)` after each
  /// frame, total = the frames used.
  void integrateStream(size_t sensor_index, const core::SensorStream& stream,
                       const std::function<void(size_t, size_t)>& progress = {}, size_t frame_step = 1,
                       size_t first = 0, size_t end = SIZE_MAX);

  size_t numSensors() const { return names_.size(); }
  const std::string& sensorName(size_t s) const { return names_.at(s); }
  int numLabels() const { return num_labels_; }
  const core::VoxelLattice& lattice() const { return lattice_; }
  bool bounded() const { return crop_grid_.has_value(); }
  /// Whether any sensor observed any voxel (so that an unbounded grid() exists).
  bool observedAnything() const;
  /// The dense grid: the bounding grid when bounded, else the box of every sensor's allocated
  /// blocks (throws std::invalid_argument when nothing was observed).
  const core::Grid& grid() const;
  const core::BlockVolume& blocks(size_t s) const { return blocks_.at(s); }
  /// Bytes the blocks of all sensors hold.
  uint64_t blockBytes() const;
  /// Voxels observed by any sensor, counted on the blocks.
  int64_t observedVoxels() const;
  /// Bytes of the dense volumes `fuse` writes for grid(), uncompressed: the combined data term,
  /// labels and TSDF, and every sensor's data term, count, TSDF (and features) — the measure of
  /// whether a scene gets them. (The data terms, the largest, are written a few slices at a
  /// time and never held whole: standardDataTermSlices.)
  uint64_t denseBytes() const;

  /// Dense copies on grid(), made on first use after the last integration; throw
  /// std::invalid_argument (naming the grid and the memory) when they do not fit in memory.
  const core::SemanticVolume& semantic(size_t s) const;
  const core::TsdfVolume& tsdf(size_t s) const;
  /// Requires featuresEnabled().
  const core::FeatureVolume& features(size_t s) const;
  const SemanticTsdfIntegrator& integrator() const { return integrator_; }
  int64_t framesIntegrated(size_t s) const { return frames_.at(s); }

  /// Uniform mean of the sensors' normalised data terms (see uniformDataTerm), cut from the
  /// blocks (uncached; no dense copy of semantic(s) is made).
  std::vector<float> standardDataTerm() const;
  /// The z-slices [z0, z0 + nz) of grid() of standardDataTerm() and of sensor `s`'s normalised
  /// data term f_s / max(n_s, 1), into `out` (nz·ny·nx × K), for writing them without holding
  /// them. Thread-safe.
  void standardDataTermSlices(int z0, int nz, float* out) const;
  void sensorDataTermSlices(size_t s, int z0, int nz, float* out) const;
  /// Which of a TSDF volume's two arrays.
  enum class TsdfArray { kDistance, kWeight };
  /// The same slices (nz·ny·nx values) of sensor `s`'s TSDF or weight, of the fused ones
  /// (fusedTsdf) and of sensor `s`'s observation counts, cut from the blocks without the dense
  /// copies that tsdf(s) and blocks(s).count(grid()) keep. Thread-safe.
  void tsdfSlices(size_t s, TsdfArray array, int z0, int nz, float* out) const;
  void fusedTsdfSlices(TsdfArray array, int z0, int nz, float* out) const;
  void countSlices(size_t s, int z0, int nz, uint32_t* out) const;
  /// Voxels observed by any sensor.
  std::vector<uint8_t> observed() const;
  /// Weight-averaged TSDF over all sensors.
  core::TsdfVolume fusedTsdf() const;
  /// fusedTsdf() of any lattice box, cut from the blocks (uncached).
  core::TsdfVolume fusedTsdf(const core::Grid& box) const;
  /// Lower corners (lattice voxels) of the boxes of `chunk_blocks`³ blocks that hold a surface
  /// tier in some sensor, ordered z, y, x: where the fused TSDF has a zero level to mesh.
  std::vector<Eigen::Vector3i> surfaceChunks(int chunk_blocks) const;
  /// Argmin labelling of standardDataTerm() — passed in, as its callers need it too and it is
  /// the largest array of a scene —, kUnknownLabel where unobserved ("input" row).
  core::LabelVolume inputLabels(const std::vector<float>& standard_data_term) const;
  /// The same from the blocks, slab by slab, for a caller that does not hold the data term.
  core::LabelVolume inputLabels() const;

 private:
  /// integrate() of frames that may be culled already (SemanticTsdfIntegrator::cull; `culled`
  /// empty or one per frame).
  IntegrationStats integrateFrames(size_t sensor_index, const std::vector<const core::Frame*>& frames,
                                   const core::PinholeIntrinsics& intrinsics, double stereo_baseline_m,
                                   const std::vector<const FrameCulling*>& culled);
  std::vector<const core::BlockVolume*> blockPtrs() const;
  /// Forgets the dense copies (after an integration).
  void invalidateDense();
  const core::Grid& gridLocked() const;
  /// Throws std::invalid_argument (naming the grid and the memory) when `bytes_per_voxel` of
  /// `g` do not fit in memory.
  void checkDense(const core::Grid& g, uint64_t bytes_per_voxel, const std::string& what) const;

  core::VoxelLattice lattice_;
  std::optional<core::Grid> crop_grid_;
  std::optional<VoxelBox> crop_;
  int num_labels_;
  std::vector<std::string> names_;
  SemanticTsdfIntegrator integrator_;
  FeatureExtractor extractor_;
  std::vector<core::BlockVolume> blocks_;
  bool features_ = false;
  std::vector<int64_t> frames_;

  // The dense copies, made on first use; the mutex makes first uses from several threads safe.
  mutable std::mutex dense_mutex_;
  mutable std::optional<core::Grid> grid_;
  mutable std::vector<std::optional<core::SemanticVolume>> semantic_;
  mutable std::vector<std::optional<core::TsdfVolume>> tsdf_;
  mutable std::vector<std::optional<core::FeatureVolume>> feature_volumes_;
};

}  // namespace semfuse::fusion
