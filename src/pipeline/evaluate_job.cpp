#include "pipeline/evaluate_job.h"

#include "eval/grid_alignment.h"
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "mesh/marching_cubes.h"

#include <stdexcept>

namespace semfuse::pipeline {

Evaluation evaluateResult(const std::string& result_dir, const core::Dataset& ds,
                          const EvaluationOptions& options) {
  if (!ds.ground_truth)
    throw std::invalid_argument("dataset '" + ds.root + "' has no ground truth label volume");
  const core::LabelVolume& gt = *ds.ground_truth;
  const core::LabelSet pred_labels = io::summaryLabels(io::readSummary(result_dir), result_dir);
  if (pred_labels != ds.labels)
    throw std::invalid_argument("prediction classes (" + std::to_string(pred_labels.classes.size()) +
                                ") differ from the ground truth's (" +
                                std::to_string(ds.labels.classes.size()) + ")");
  const io::ResultVolumes pred = io::readResultVolumes(result_dir + "/volumes.npz");
  core::LabelVolume labels(gt.grid);
  labels.labels = eval::resampleToGrid(pred.labels().labels, pred.grid, gt.grid, core::kUnknownLabel);
  const std::vector<uint8_t> observed = eval::resampleToGrid(pred.observed(), pred.grid, gt.grid, uint8_t{0});

  Evaluation e;
  const eval::VolumeMetrics& m = e.volumes = eval::evaluateVolumes(labels, gt, ds.labels, &observed);
  nlohmann::json& j = e.json;
  j["grid"] = {{"dims", {gt.grid.dims.x(), gt.grid.dims.y(), gt.grid.dims.z()}},
               {"voxel_size_m", gt.grid.voxel_size_m}};
  j["gt_occupied"] = m.gt_occupied;
  j["gt_free"] = m.gt_free;
  j["gt_unknown"] = m.gt_unknown;
  j["sa"] = m.semantic_accuracy;
  j["fa"] = m.free_accuracy;
  j["observed_occupied"] = m.observed_occupied;
  j["sa_observed"] = m.sa_observed;
  j["completion_tp_rate"] = m.completion_tp_rate;
  j["surface_distance_vox"] = m.surface_distance_vox;
  j["miou"] = m.miou;
  nlohmann::json per_class = nlohmann::json::array();
  for (const auto& c : m.classes)
    per_class.push_back({{"class", c.name}, {"iou", c.iou}, {"gt_voxels", c.gt_voxels}, {"pred_voxels", c.pred_voxels}});
  j["classes"] = per_class;
  if (const std::optional<core::LabelVolume> visible_gt = ds.visibleGroundTruth()) {
    const eval::VolumeMetrics& v = *(e.visible = eval::evaluateVolumes(labels, *visible_gt, ds.labels, &observed));
    j["gt_visible_occupied"] = v.gt_occupied;
    j["gt_visible_free"] = v.gt_free;
    j["sa_visible"] = v.semantic_accuracy;
    j["fa_visible"] = v.free_accuracy;
    j["tp_visible"] = v.completion_tp_rate;
    j["dist_visible_vox"] = v.surface_distance_vox;
    j["miou_visible"] = v.miou;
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
