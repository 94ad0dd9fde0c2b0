// `semfuse eval`: metrics of a reconstruction (fuse or reconstruct output) against a scene's
// ground truth (docs/metrics.md).
#include "commands.h"
#include "dataset_arg.h"

#include "core/error.h"
#include "eval/metrics.h"
#include "io/atomic_file.h"
#include "io/npz.h"
#include "mesh/marching_cubes.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

namespace semfuse::cli {

namespace {

struct EvalArgs {
  std::string pred, gt, format = "auto", out;
  double threshold_m = 0.05;
  size_t samples = 200000;
  uint64_t seed = 0;
};

struct Prediction {
  core::LabelVolume labels;
  std::vector<uint8_t> observed;  ///< TSDF weight > 0: inside the band of an observation
  std::vector<std::string> classes;
};

Prediction readPrediction(const std::string& dir) {
  const std::string summary_path = dir + "/summary.json";
  std::ifstream in(summary_path);
  if (!in) throw core::IoError(summary_path, "cannot open (is --pred a semfuse result directory?)");
  nlohmann::json summary;
  try {
    summary = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw core::IoError(summary_path, std::string("invalid JSON: ") + e.what());
  }
  Prediction p;
  p.classes = summary.at("classes").get<std::vector<std::string>>();
  const std::string npz_path = dir + "/volumes.npz";
  const auto arrays = io::readNpz(npz_path);
  auto get = [&](const char* name) -> const io::NpyArray& {
    const auto it = arrays.find(name);
    if (it == arrays.end()) throw core::IoError(npz_path, std::string("missing array '") + name + "'");
    return it->second;
  };
  const auto origin = get("origin").as<double>();
  const auto dims = get("dims").as<int32_t>();
  const auto vs = get("voxel_size").as<double>();
  if (origin.size() != 3 || dims.size() != 3 || vs.size() != 1)
    throw core::IoError(npz_path, "origin, dims or voxel_size has the wrong size");
  core::Grid g;
  g.origin_m = {origin[0], origin[1], origin[2]};
  g.dims = {dims[0], dims[1], dims[2]};
  g.voxel_size_m = vs[0];
  g.validate(npz_path);
  p.labels = core::LabelVolume(g);
  p.labels.labels = get("labels").as<uint8_t>();
  if (static_cast<int64_t>(p.labels.labels.size()) != g.numVoxels())
    throw core::IoError(npz_path, "'labels' does not match dims");
  p.observed.assign(p.labels.labels.size(), 0);
  // fuse writes the TSDF weight, reconstruct the observation count: either > 0 = observed.
  const char* observed_key = arrays.count("weight") ? "weight" : arrays.count("count") ? "count" : nullptr;
  if (observed_key) {
    const auto w = get(observed_key).as<float>();
    if (w.size() != p.observed.size()) throw core::IoError(npz_path, std::string("'") + observed_key + "' does not match dims");
    for (size_t v = 0; v < w.size(); ++v) p.observed[v] = w[v] > 0;
  }
  return p;
}

/// Nearest-voxel resampling of `src` onto `dst` (same voxel size); outside → `fill`.
template <typename T>
std::vector<T> resample(const std::vector<T>& src, const core::Grid& from, const core::Grid& to, T fill) {
  if (std::abs(from.voxel_size_m - to.voxel_size_m) > 1e-9 * to.voxel_size_m)
    throw std::invalid_argument("prediction voxel size " + std::to_string(from.voxel_size_m) +
                                " m differs from the ground truth's " +
                                std::to_string(to.voxel_size_m) + " m; fuse at the same --voxel-size");
  std::vector<T> out(static_cast<size_t>(to.numVoxels()), fill);
  const Eigen::Vector3d shift = (to.origin_m - from.origin_m) / to.voxel_size_m;
  const Eigen::Vector3i off = shift.array().round().cast<int>();
  for (int k = 0; k < to.dims.z(); ++k)
    for (int j = 0; j < to.dims.y(); ++j)
      for (int i = 0; i < to.dims.x(); ++i) {
        const int a = i + off.x(), b = j + off.y(), c = k + off.z();
        if (from.contains(a, b, c)) out[to.index(i, j, k)] = src[from.index(a, b, c)];
      }
  return out;
}

core::LabelVolume occupancy(const core::LabelVolume& v, int free_label) {
  core::LabelVolume occ(v.grid, 1);
  for (size_t i = 0; i < v.labels.size(); ++i) occ.labels[i] = v.labels[i] < free_label ? 0 : 1;
  return occ;
}

void runEval(const EvalArgs& a) {
  const core::Dataset ds = openDatasetArg(a.gt, a.format);
  if (!ds.ground_truth)
    throw std::invalid_argument("dataset '" + a.gt + "' has no ground truth label volume");
  const core::LabelVolume& gt = *ds.ground_truth;
  Prediction pred = readPrediction(a.pred);
  if (pred.classes != ds.classes)
    throw std::invalid_argument("prediction classes (" + std::to_string(pred.classes.size()) +
                                ") differ from the ground truth's (" +
                                std::to_string(ds.classes.size()) + ")");
  core::LabelVolume labels(gt.grid);
  labels.labels = resample(pred.labels.labels, pred.labels.grid, gt.grid, core::kUnknownLabel);
  const std::vector<uint8_t> observed = resample(pred.observed, pred.labels.grid, gt.grid, uint8_t{0});

  const eval::VolumeMetrics m = eval::evaluateVolumes(labels, gt, ds.classes, &observed);
  nlohmann::json j;
  j["pred"] = a.pred;
  j["gt"] = a.gt;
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

  const int free_label = ds.freeLabel();
  const core::TriangleMesh pred_mesh = mesh::labelSurface(occupancy(labels, free_label), 0);
  const core::TriangleMesh gt_mesh = mesh::labelSurface(occupancy(gt, free_label), 0);
  if (!pred_mesh.empty() && !gt_mesh.empty()) {
    const eval::MeshMetrics mm = eval::evaluateMeshes(pred_mesh, gt_mesh, a.threshold_m, a.samples, a.seed);
    j["mesh"] = {{"threshold_m", mm.threshold_m}, {"accuracy_m", mm.accuracy_m},
                 {"completeness_m", mm.completeness_m}, {"precision", mm.precision},
                 {"recall", mm.recall}, {"fscore", mm.fscore}, {"samples", mm.samples}};
  }
  j["seed"] = a.seed;

  std::printf("SA %.4f  FA %.4f  SA(observed) %.4f  TP %.4f  dist %.3f vox  mIoU %.4f\n",
              m.semantic_accuracy, m.free_accuracy, m.sa_observed, m.completion_tp_rate,
              m.surface_distance_vox, m.miou);
  if (j.contains("mesh"))
    std::printf("mesh: accuracy %.4f m  completeness %.4f m  F@%.3f %.4f\n",
                j["mesh"]["accuracy_m"].get<double>(), j["mesh"]["completeness_m"].get<double>(),
                a.threshold_m, j["mesh"]["fscore"].get<double>());
  for (const auto& c : m.classes)
    if (c.gt_voxels > 0) std::printf("  %-12s IoU %.4f  (%lld GT voxels)\n", c.name.c_str(), c.iou, static_cast<long long>(c.gt_voxels));
  const std::string out = a.out.empty() ? a.pred + "/metrics.json" : a.out;
  io::writeTextFile(out, j.dump(2) + "\n");
}

}  // namespace

void registerEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Metrics of a reconstruction against ground truth");
  cmd->footer(R"(Metrics (docs/metrics.md): SA, FA, SA over observed voxels (sa_observed), completion
TP rate, mean surface distance (voxels), per-class IoU and mIoU, mesh accuracy / completeness /
F-score. Written to --out (default PRED/metrics.json) and printed.

Examples:
  semfuse eval --pred out/scene0 --gt sim/scene_0000
  semfuse eval --pred out/room --gt builtin:room --threshold 0.05 --out room_metrics.json)");
  cmd->add_option("--pred,-p", args->pred, "Result directory (volumes.npz + summary.json)")->required();
  cmd->add_option("--gt,-g", args->gt, "Dataset with ground truth (native directory or builtin:room)")->required();
  cmd->add_option("--format", args->format, "Layout of --gt")
      ->check(CLI::IsMember({"auto", "native"}))->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Metrics JSON (default: PRED/metrics.json)");
  cmd->add_option("--threshold", args->threshold_m, "Distance threshold of the mesh F-score (m)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--samples", args->samples, "Points sampled on each mesh")->check(CLI::Range(1000, 100000000))->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of the mesh sampling")->capture_default_str();
  cmd->callback([args] { runEval(*args); });
}

}  // namespace semfuse::cli
