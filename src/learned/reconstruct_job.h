#pragma once
/// @file A dataset reconstructed by a trained model into a result directory (the `reconstruct`
/// verb): labels, class probabilities, per-class meshes, per-sensor confidences, summary
/// (docs/outputs.md).

#include "core/dataset.h"
#include "core/grid.h"
#include "nn/reconstruction_model.h"
#include "pipeline/fuse_job.h"
#include "pipeline/fusion_weights.h"
#include "pipeline/job_progress.h"

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::pipeline {

/// The sensors a model reads from a dataset. `requested` non-empty: exactly those (standard
/// models only, nn::ReconstructionModel::useSensors). Else the model's own; but a standard
/// model — the uniform mean has no per-sensor weights — applied to a dataset that has none of
/// its sensors averages all of the dataset's (`averages_all_of_the_dataset`). Empty `sensors`:
/// keep the model's.
struct SensorChoice {
  std::vector<std::string> sensors;
  bool averages_all_of_the_dataset = false;
};
SensorChoice chooseSensors(const nn::ModelConfig& model, const core::Dataset& dataset,
                           const std::vector<std::string>& requested);

/// Statistics of one sensor's confidence over the voxels it observed (count > 0).
struct ConfidenceStats {
  double mean_observed = 0;
  float max = 0;
  int64_t observed_voxels = 0;
};
ConfidenceStats confidenceStats(const std::vector<float>& confidence, const std::vector<float>& count);

/// The shipped model for a sensor set, from `models_dir`: "<s1>+<s2>….learned.pt", then
/// "….standard.pt" for the sensors in the order given (when any are given), then the
/// single-sensor default "kinect.standard.pt". Throws core::ModelError
/// naming the directory when none of them exists.
/// For a dataset without semantics (core::LabelSet::geometry(): 7-Scenes, TUM) the candidates are
/// "<s1>+<s2>….geometry.pt", then "kinect.geometry.pt".
std::string defaultModelPath(const std::string& models_dir, const std::vector<std::string>& sensors,
                             const core::LabelSet& dataset_labels);

struct ReconstructRequest {
  std::vector<std::string> sensors;  ///< see chooseSensors
  double voxel_size_m = 0;           ///< 0: the model's
  int frame_step = 1;                ///< fuse every k-th frame
  int tile_voxels = 0;               ///< nn::ReconstructOptions
  int margin_voxels = nn::kDefaultTileMargin;
  /// Hand-crafted sensor weights for a standard-fusion model (pipeline/fusion_weights.h).
  FusionWeighting weighting = FusionWeighting::kModel;
  /// The model's sensors split each trajectory (fusion::DatasetFusionOptions::split_views).
  bool split_views = false;
  /// The scene box (min, max corners, world metres); none: the dataset's or the observed one.
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> bounds_m;
  /// Unobserved context beyond the scene's faces (nn::ReconstructOptions::border_voxels);
  /// negative: kObservedBoxBorder when the grid is the box of what was observed (no ground
  /// truth, stored bounds or bounds_m), else 0.
  int border_voxels = -1;
};

/// The automatic border of a box of what was observed, in voxels: enough that the structure a
/// network builds at its border falls outside the kept scene (docs/model.md).
inline constexpr int kObservedBoxBorder = 16;

struct ReconstructReport {
  core::Grid grid;
  size_t meshes = 0, confidence_maps = 0;
  int tiles = 1;
  int tiles_without_data = 0;
  double network_seconds = 0;
};

/// A dataset run through a model, in memory.
struct ReconstructedScene {
  /// The model's input, read tile by tile (hand-crafted weights applied to every tile).
  std::unique_ptr<core::SceneTiles> input;
  nn::Reconstruction reconstruction;
  std::vector<std::string> split_views;
  double fuse_seconds = 0, network_seconds = 0;
};

/// Fuses the model's sensors of `dataset` (pipeline/fuseModelInputTiles, the model's band and
/// voxel size) and runs the model on the whole scene (tiled when it does not fit, each tile cut
/// from the fused blocks). Throws
/// core::ModelError naming the dataset and model when they do not fit together; progress stages
/// "fuse <sensor>" and "reconstruct".
ReconstructedScene reconstructDataset(nn::ReconstructionModel& model, const std::string& model_path,
                                      const core::Dataset& dataset, const ReconstructRequest& request,
                                      const JobProgress& progress = {});

/// reconstructDataset, then writes
/// volumes.npz, mesh_<class>.ply, confidence_<sensor>.png and summary.json into `dir` (existing
/// and empty; the caller stages it).
ReconstructReport reconstructToDirectory(nn::ReconstructionModel& model, const std::string& model_path,
                                         const core::Dataset& dataset, const ReconstructRequest& request,
                                         const JobInfo& info, const std::string& dir,
                                         const JobProgress& progress = {});

}  // namespace semfuse::pipeline
