#pragma once
/// @file A result directory scored against a dataset's ground truth (the `eval` verb,
/// docs/metrics.md).

#include "core/dataset.h"
#include "eval/metrics.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace semfuse::pipeline {

struct EvaluationOptions {
  double threshold_m = 0.05;  ///< of the mesh F-score
  size_t samples = 200000;    ///< points sampled on each mesh
  uint64_t seed = 0;          ///< of the mesh sampling
};

struct Evaluation {
  eval::VolumeMetrics volumes;  ///< against the full ground truth
  /// Against the visible ground truth (the paper's protocol), when the dataset has its mask.
  std::optional<eval::VolumeMetrics> visible;
  std::optional<eval::MeshMetrics> mesh;  ///< when both occupancy surfaces are non-empty
  nlohmann::json json;                    ///< everything, as metrics.json holds it
};

/// Reads result_dir's summary.json and volumes.npz (a `fuse` or `reconstruct` output), brings
/// its labels and observed voxels onto the ground truth's grid (nearest voxel, any voxel size), and measures
/// the volume metrics against the full ground truth and, where the dataset has its visibility
/// mask, against the visible one (keys *_visible), and the occupancy-surface mesh metrics. Throws std::invalid_argument when
/// the dataset has no ground truth or other classes, core::IoError naming a malformed file.
Evaluation evaluateResult(const std::string& result_dir, const core::Dataset& dataset,
                          const EvaluationOptions& options = {});

/// The same scores for labels in memory (`pred_labels` their label set; `observed`, one per
/// voxel or empty, marks the voxels inside the band of an observation, for sa_observed).
Evaluation evaluateLabels(const core::LabelVolume& labels, const std::vector<uint8_t>& observed,
                          const core::LabelSet& pred_labels, const core::Dataset& dataset,
                          const EvaluationOptions& options = {});

}  // namespace semfuse::pipeline
