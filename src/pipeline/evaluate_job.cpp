#include "pipeline/evaluate_job.h"

#include "eval/grid_alignment.h"
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "mesh/marching_cubes.h"

#include <stdexcept>

namespace semfuse::pipeline {

namespace {

/// metrics.json keys of the scores measured under each protocol (docs/metrics.md).
struct ScoreKeys {
  const char *occupied, *free, *sa, *fa, *tp, *dist, *miou;
};
constexpr ScoreKeys kFullKeys{"gt_occupied", "gt_free", "sa", "fa", "completion_tp_rate", "surface_distance_vox", "miou"};
constexpr ScoreKeys kVisibleKeys{"gt_visible_occupied", "gt_visible_free", "sa_visible", "fa_visible",
                                 "tp_visible", "dist_visible_vox", "miou_visible"};

void addScores(nlohmann::json& j, const eval::VolumeMetrics& m, const ScoreKeys& k) {
  j[k.occupied] = m.gt_occupied;
  j[k.free] = m.gt_free;
  j[k.sa] = m.semantic_accuracy;
  j[k.fa] = m.free_accuracy;
  j[k.tp] = m.completion_tp_rate;
  j[k.dist] = m.surface_distance_vox;
  j[k.miou] = m.miou;
}

}  // namespace

Evaluation evaluateResult(const std::string& result_dir, const core::Dataset& ds,
                          const EvaluationOptions& options) {
  if (!ds.ground_truth)
    throw std::invalid_argument("dataset '" + ds.root + "' has no ground truth label volume");
  const core::LabelSet pred_labels = io::summaryLabels(io::readSummary(result_dir), result_dir);
  const io::ResultVolumes pred = io::readResultVolumes(result_dir + "/volumes.npz");
  return evaluateLabels(pred.labels(), pred.observed(), pred_labels, ds, options);
}

Evaluation evaluateLabels(const core::LabelVolume& predicted, const std::vector<uint8_t>& predicted_observed,
                          const core::LabelSet& pred_labels, const core::Dataset& ds,
                          const EvaluationOptions& options) {
  if (!ds.ground_truth)
    throw std::invalid_argument("dataset '" + ds.root + "' has no ground truth label volume");
  const core::LabelVolume& gt = *ds.ground_truth;
  if (pred_labels != ds.labels)
    throw std::invalid_argument("prediction classes (" + std::to_string(pred_labels.classes.size()) +
                                ") differ from the ground truth's (" +
                                std::to_string(ds.labels.classes.size()) + ")");
  if (predicted.labels.size() != size_t(predicted.grid.numVoxels()) ||
      (!predicted_observed.empty() && predicted_observed.size() != predicted.labels.size()))
    throw std::invalid_argument("predicted labels and observed mask do not match their grid " +
                                predicted.grid.describe());
  core::LabelVolume labels(gt.grid);
  labels.labels = eval::resampleToGrid(predicted.labels, predicted.grid, gt.grid, core::kUnknownLabel);
  std::vector<uint8_t> observed;
  if (!predicted_observed.empty())
    observed = eval::resampleToGrid(predicted_observed, predicted.grid, gt.grid, uint8_t{0});

  Evaluation e;
  const eval::VolumeMetrics& m = e.volumes = eval::evaluateVolumes(labels, gt, ds.labels, observed.empty() ? nullptr : &observed);
  nlohmann::json& j = e.json;
  j["grid"] = {{"dims", {gt.grid.dims.x(), gt.grid.dims.y(), gt.grid.dims.z()}},
               {"voxel_size_m", gt.grid.voxel_size_m}};
  addScores(j, m, kFullKeys);
  j["gt_unknown"] = m.gt_unknown;
  j["observed_occupied"] = m.observed_occupied;
  j["sa_observed"] = m.sa_observed;
  nlohmann::json per_class = nlohmann::json::array();
  for (const auto& c : m.classes)
    per_class.push_back({{"class", c.name}, {"iou", c.iou}, {"gt_voxels", c.gt_voxels}, {"pred_voxels", c.pred_voxels}});
  j["classes"] = per_class;
  if (const std::optional<core::LabelVolume> visible_gt = ds.visibleGroundTruth()) {
    addScores(j, *(e.visible = eval::evaluateVolumes(labels, *visible_gt, ds.labels, observed.empty() ? nullptr : &observed)), kVisibleKeys);
  }

  const int free_label = ds.labels.freeLabel();
  const core::TriangleMesh pred_mesh = mesh::labelSurface(eval::occupancy(labels, free_label), 0);
  const core::TriangleMesh gt_mesh = mesh::labelSurface(eval::occupancy(gt, free_label), 0);
  if (!pred_mesh.empty() && !gt_mesh.empty()) {
    const eval::MeshMetrics mm = eval::evaluateMeshes(pred_mesh, gt_mesh, options.threshold_m, options.samples, options.seed);
    e.mesh = mm;
    j["mesh"] = {{"threshold_m", mm.threshold_m}, {"accuracy_m", mm.accuracy_m},
                 {"completeness_m", mm.completeness_m}, {"precision", mm.precision},
                 {"recall", mm.recall}, {"fscore", mm.fscore}, {"samples", mm.samples}};
  }
  j["seed"] = options.seed;
  return e;
}

}  // namespace semfuse::pipeline
