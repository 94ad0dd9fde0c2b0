#pragma once
/// @file A dataset fused into a model's input: the named sensors' volumes on one grid, read
/// from / written to the fused-scene cache when one is given.

#include "core/dataset.h"
#include "core/scene_tiles.h"
#include "core/scene_volumes.h"
#include "fusion/dataset_fusion.h"
#include "io/scene_cache.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::pipeline {

/// Settings of the fusion that produces a model's input (a model records the ones it was
/// trained with: ModelConfig::voxel_size_m, band_voxels).
struct ModelInputSettings {
  double voxel_size_m = 0.05;
  double band_voxels = 2.0;
  bool features = true;  ///< learned-confidence models need them
  int frame_step = 1;    ///< fuse every k-th frame (fusion::DatasetFusionOptions::frame_step)
  /// Sensors splitting the trajectory between them (fusion::DatasetFusionOptions::split_views).
  std::vector<std::string> split_views;
  /// The dataset was made geometry-only (core::geometryOnly): kept apart in the cache.
  bool geometry_only = false;
  /// A box given by the user (fusion::DatasetFusionOptions::bounds_m); none: chooseSceneGrid's.
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;
};

/// The grid a model's input is fused on (fusion::chooseSceneGrid under `settings`): its source
/// says whether it is the dataset's own box or, "observed", just the extent of what was seen.
fusion::SceneGrid modelInputGrid(const core::Dataset& dataset, const ModelInputSettings& settings);

/// The fused-scene cache key of `sensor`'s volumes under `settings` (its view part included).
io::SceneCacheKey sensorCacheKey(const ModelInputSettings& settings, const std::string& sensor);

/// Fuses `sensors` of `dataset` (all of them in one pass, bounded or not as fuseModelInput
/// decides, no cache) and keeps the fused blocks, from which the networks cut their tiles
/// (fusion/fused_scene_tiles.h): nothing is dense over the whole scene. Errors as fuseModelInput.
std::unique_ptr<core::SceneTiles> fuseModelInputTiles(const core::Dataset& dataset,
                                                      const std::vector<std::string>& sensors,
                                                      const ModelInputSettings& settings,
                                                      const fusion::ProgressFn& progress = {});

/// Fuses `sensors` of `dataset` on the grid fusion::chooseSceneGrid picks (the ground truth's
/// when it has one at this voxel size; the ground truth is then attached), or unbounded on the
/// box of what they observe together (then without the cache). A named sensor
/// without frames gets all-zero volumes (unobserved everywhere) and a warning on stderr; an
/// unknown name throws std::invalid_argument listing the available ones, and so do sensors of
/// which none has frames. With `cache_dir` non-empty, each sensor's volumes are read from /
/// written to cache_dir (io/scene_cache.h) and only the missing ones are fused.
core::SceneVolumes fuseModelInput(const core::Dataset& dataset,
                                  const std::vector<std::string>& sensors,
                                  const ModelInputSettings& settings,
                                  const std::string& cache_dir = "",
                                  const fusion::ProgressFn& progress = {});

}  // namespace semfuse::pipeline
