#pragma once
/// @file A trained semantic fusion model (confidence networks + reconstruction network) behind a
/// torch-free interface: create, load/save checkpoints, reconstruct whole scenes in tiles.

#include "core/label_volume.h"
#include "nn/model_config.h"
#include "core/scene_tiles.h"
#include "core/scene_volumes.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace semfuse::nn {

/// Overlap added on every side of a tile; measured so that ≥ 99.9 % of the labels equal those
/// of untiled inference: the shipped model on a held-out room needs 24 (99.977 %; 16 gives
/// 99.78 %), docs/benchmarks.md, `bench_nn --margin-curve`.
constexpr int kDefaultTileMargin = 24;

struct ReconstructOptions {
  /// Core tile size along x and y in voxels (rounded up to the level multiple); tiles span the
  /// whole z range. 0: one tile if the scene fits `memory_budget_bytes`, else the largest tiles
  /// that do.
  int tile_voxels = 0;
  int margin_voxels = kDefaultTileMargin;
  /// Unobserved voxels the network sees beyond every face of the scene (rounded up to the level
  /// multiple, at most the margin; not in the output). 0: the scene's faces are the network's
  /// border, as in training, where a generated room's grid ends at its walls. A scan whose box is
  /// just the extent of what was observed wants context there: at its own border the network
  /// builds structure (docs/model.md, "The border of the scene").
  int border_voxels = 0;
  /// 0: half the memory the kernel reports as available.
  uint64_t memory_budget_bytes = 0;
  /// Called as (iterations done, total iterations over all tiles).
  std::function<void(size_t done, size_t total)> progress;
};

struct Reconstruction {
  core::Grid grid;
  int num_labels = 0;
  std::vector<float> probabilities;  ///< numVoxels × K, label fastest
  core::LabelVolume labels;          ///< argmax of the probabilities
  /// Learned models: c_s per voxel for every model sensor (0 where unobserved); else empty.
  std::vector<std::vector<float>> confidences;
  int tiles = 1;
  /// Tiles whose box (margin included) no sensor observed: they take the network's response to
  /// no data, computed once per tile shape instead of once per tile.
  int tiles_without_data = 0;
  int tile_voxels = 0;  ///< core tile size used (0 when untiled)
  int margin_voxels = 0;
  int border_voxels = 0;  ///< context beyond the scene's faces used (ReconstructOptions)
};

class ReconstructionModel {
 public:
  /// A freshly initialised model (weights drawn from `seed`).
  static ReconstructionModel create(const ModelConfig& config, uint64_t seed);
  /// Reads a checkpoint; throws core::ModelError naming the file when it is missing, not a
  /// semfuse checkpoint, or inconsistent.
  static ReconstructionModel load(const std::string& path);
  /// Writes a checkpoint atomically (temporary file + rename). `training` is stored alongside
  /// (the training log and state; empty for inference-only models).
  void save(const std::string& path, const nlohmann::json& training = {}) const;

  ReconstructionModel(ReconstructionModel&&) noexcept;
  ReconstructionModel& operator=(ReconstructionModel&&) noexcept;
  ~ReconstructionModel();

  const ModelConfig& config() const;
  /// The training record of a loaded checkpoint (options, seed, log), or null.
  const nlohmann::json& training() const;
  int64_t numParameters() const;

  /// Standard models only: combine these sensors instead of the ones trained with (the uniform
  /// mean has no per-sensor weights). Throws core::ModelError for a learned model whose sensors
  /// differ.
  void useSensors(const std::vector<std::string>& sensors);

  /// Throws core::ModelError (mentioning `what`, e.g. the dataset) when the scene's classes or
  /// sensors do not match the model, or a learned model lacks the features it needs.
  void checkCompatible(const core::SceneTiles& scene, const std::string& what) const;
  void checkCompatible(const core::SceneVolumes& scene, const std::string& what) const;
  /// Runs the model on the whole scene (padded to the level multiple, tiled if needed), reading
  /// each tile's box, margin included, from `scene` when it runs. Only the output is dense over
  /// the whole scene; throws std::invalid_argument naming the grid when it does not fit in memory.
  Reconstruction reconstruct(const core::SceneTiles& scene, const ReconstructOptions& options = {}) const;
  Reconstruction reconstruct(const core::SceneVolumes& scene, const ReconstructOptions& options = {}) const;
  /// Estimated peak bytes per voxel of inference (used to choose tiles).
  uint64_t inferenceBytesPerVoxel() const;

  struct Impl;
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  explicit ReconstructionModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// LibTorch intra-op threads (it starts with 1 here); n <= 0: all cores.
void setComputeThreads(int n);

}  // namespace semfuse::nn
