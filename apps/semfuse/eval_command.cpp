// `semfuse eval`: metrics of a reconstruction (fuse or reconstruct output) against a scene's
// ground truth (docs/metrics.md).
#include "commands.h"
#include "dataset_arg.h"

#include "core/atomic_file.h"
#include "pipeline/evaluate_job.h"
#include "pipeline/report.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

namespace semfuse::cli {

namespace {

struct EvalArgs {
  std::string pred, gt, format = "auto", out;
  double threshold_m = 0.05;
  size_t samples = 200000;
  uint64_t seed = 0;
};

void runEval(const EvalArgs& a) {
  const core::Dataset ds = openDatasetArg(a.gt, a.format);
  const pipeline::Evaluation e = pipeline::evaluateResult(a.pred, ds, {a.threshold_m, a.samples, a.seed});
  nlohmann::json j = e.json;
  j["pred"] = a.pred;
  j["gt"] = a.gt;
  const eval::VolumeMetrics& m = e.volumes;
  std::printf("SA %.4f  FA %.4f  SA(observed) %.4f  TP %.4f  dist %.3f vox  mIoU %.4f\n",
              m.semantic_accuracy, m.free_accuracy, m.sa_observed, m.completion_tp_rate,
              m.surface_distance_vox, m.miou);
  if (e.visible)
    std::printf("visible: SA %.4f  FA %.4f  TP %.4f  dist %.3f vox  mIoU %.4f\n", e.visible->semantic_accuracy,
                e.visible->free_accuracy, e.visible->completion_tp_rate, e.visible->surface_distance_vox,
                e.visible->miou);
  if (e.mesh)
    std::printf("mesh: accuracy %.4f m  completeness %.4f m  F@%.3f %.4f\n", e.mesh->accuracy_m,
                e.mesh->completeness_m, a.threshold_m, e.mesh->fscore);
  for (const auto& c : m.classes)
    if (c.gt_voxels > 0) std::printf("  %-12s IoU %.4f  (%lld GT voxels)\n", c.name.c_str(), c.iou, static_cast<long long>(c.gt_voxels));
  core::writeTextFile(a.out.empty() ? a.pred + "/metrics.json" : a.out, j.dump(2) + "\n");
  // The result's report shows the metrics it sits next to.
  if (a.out.empty()) std::printf("report: %s\n", pipeline::writeReport(a.pred).c_str());
}

}  // namespace

void registerEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Metrics of a reconstruction against ground truth");
  cmd->footer(R"(Metrics (docs/metrics.md): SA, FA, SA over observed voxels (sa_observed), completion
TP rate, mean surface distance (voxels), per-class IoU and mIoU, mesh accuracy / completeness /
F-score, against the full ground truth; where the dataset records which voxels a dense perfect
trajectory sees (generated rooms), also against that visible ground truth, the paper's protocol
(sa_visible, fa_visible, tp_visible, dist_visible_vox). Written to --out (default
PRED/metrics.json) and printed.

Examples:
  semfuse eval --pred out/scene0 --gt sim/scene_0000
  semfuse eval --pred out/room --gt builtin:room --threshold 0.05 --out room_metrics.json)");
  cmd->add_option("--pred,-p", args->pred, "Result directory (volumes.npz + summary.json)")->required();
  cmd->add_option("--gt,-g", args->gt, "Dataset with ground truth (native directory or builtin:room)")->required();
  cmd->add_option("--format", args->format, "Layout of --gt")
      ->check(CLI::IsMember({"auto", "native", "nyu"}))->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Metrics JSON (default: PRED/metrics.json)");
  cmd->add_option("--threshold", args->threshold_m, "Distance threshold of the mesh F-score (m)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--samples", args->samples, "Points sampled on each mesh")->check(CLI::Range(1000, 100000000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the mesh sampling")->capture_default_str();
  cmd->callback([args] { runEval(*args); });
}

}  // namespace semfuse::cli
