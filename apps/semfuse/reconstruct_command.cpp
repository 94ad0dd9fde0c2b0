// `semfuse reconstruct`: fuse a dataset and run a trained model on the whole scene: labels,
// class probabilities, per-class meshes, per-sensor confidences (docs/outputs.md).
#include "commands.h"
#include "dataset_arg.h"
#include "progress.h"

#include "core/atomic_file.h"
#include "core/timer.h"
#include "nn/reconstruction_model.h"
#include "learned/reconstruct_job.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>

namespace semfuse::cli {

namespace {

struct ReconstructArgs {
  std::string dataset = "builtin:room";
  std::string format = "auto";
  std::string model;  ///< empty: the shipped model for --sensors (pipeline::defaultModelPath)
  std::string out;
  std::vector<std::string> sensors;
  double voxel_size_m = 0;
  int frame_step = 1;
  std::vector<double> bounds;
  int tile = 0;
  int margin = nn::kDefaultTileMargin;
  int border = -1;
  std::string weighting = "model";
  bool split_views = false;
  int threads = 0;
  bool force = false;
  bool quiet = false;
};

void runReconstruct(const ReconstructArgs& a, const std::string& command_line) {
  const core::Stopwatch clock;
  nn::setComputeThreads(a.threads);
  const auto bounds = boundsArg(a.bounds);  // a bad box fails before anything is written
  core::StagingDirectory staging(a.out, a.force);  // refuse early if --out exists
  const core::Dataset dataset = openDatasetArg(a.dataset, a.format);
  const std::string model_path =
      a.model.empty() ? pipeline::defaultModelPath(SEMFUSE_MODELS_DIR, a.sensors, dataset.labels) : a.model;
  nn::ReconstructionModel model = nn::ReconstructionModel::load(model_path);
  pipeline::ReconstructRequest request;
  request.sensors = a.sensors;
  request.voxel_size_m = a.voxel_size_m;
  request.frame_step = a.frame_step;
  request.tile_voxels = a.tile;
  request.margin_voxels = a.margin;
  request.border_voxels = a.border;
  request.weighting = pipeline::parseFusionWeighting(a.weighting);
  request.split_views = a.split_views;
  request.bounds_m = bounds;
  TerminalProgress progress(!a.quiet);
  const pipeline::ReconstructReport r = pipeline::reconstructToDirectory(
      model, model_path, dataset, request, {command_line, a.format}, staging.path().string(),
      progress.callbacks());
  staging.commit();
  if (!a.quiet) {
    const std::string without_data = r.tiles_without_data ? ", " + std::to_string(r.tiles_without_data) + " without data" : "";
    std::fprintf(stderr, "wrote %s: volumes.npz, %zu meshes, %zu confidence maps, summary.json, index.html (%.1f s; network %.1f s, %d tile(s)%s)\n",
                 a.out.c_str(), r.meshes, r.confidence_maps, clock.seconds(), r.network_seconds, r.tiles, without_data.c_str());
  }
}

}  // namespace

void registerReconstructCommand(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* cmd = app.add_subcommand(
      "reconstruct", "Fuse a dataset and run a trained model: labelled voxels, class meshes, confidences");
  cmd->footer(R"(Outputs (in --out): volumes.npz (labels, probabilities [z, y, x, K], count, and
confidence_<sensor> for learned-confidence models), mesh_<class>.ply (p = 0.5 surface of each
class, watertight), confidence_<sensor>.png (horizontal slices at 20/40/60 % height), summary.json,
index.html (a report to open in a browser: render, class legend, metrics once `eval` has run,
confidence slices, links to the files).
The whole scene is processed at once when it fits half the available memory, else in tiles
(--tile) with --margin voxels of overlap, each cut from the fused blocks when it runs; tiles that
no sensor observed share one computed response (docs/model.md). A box that is just what the frames
observed (no ground truth, stored bounds or --bounds) is run with --border voxels of unobserved
context past its faces, so that no walls are built on them. Without --model a shipped model is used
(models/README.md): the one trained for --sensors (models/<s1>+<s2>.learned.pt, else
.standard.pt), else the single-sensor default (models/kinect.standard.pt); for depth without
semantics (7-Scenes, TUM: K = 2) models/<s1>+<s2>.geometry.pt, else models/kinect.geometry.pt.

Examples:
  semfuse reconstruct --out out/room                          # built-in room, default model
  semfuse reconstruct --dataset sim/scene_0012 --model kinect.pt --out out/s12
  semfuse reconstruct --dataset ../shared/data/7scenes-50 --out out/7scenes   # geometry model
  semfuse reconstruct --dataset tum/rgbd_dataset_freiburg1_desk --bounds -2,-2,-1,2,2,2 --out out/tum
  semfuse reconstruct --dataset sim/scene_0012 --model ks.pt --out out/s12-learned
  semfuse reconstruct --dataset test/scene_0003 --sensors kinect,noisy-kinect --frame-step 10 --out out/t3
  semfuse reconstruct --dataset test/scene_0003 --model models/kinect+stereo-sgbm.standard.pt \
      --weighting inverse-variance --out out/t3-inverse-variance
  semfuse eval --pred out/s12 --gt sim/scene_0012)");
  cmd->add_option("--dataset,-d", args->dataset, "Dataset (native directory, other layouts, builtin:room)")->capture_default_str();
  cmd->add_option("--model,-m", args->model, "Model checkpoint (semfuse train; default: the shipped one for --sensors)");
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist unless --force)")->required();
  cmd->add_option("--sensors", args->sensors, "Sensors to use (a learned model: exactly its own; default: the model's)")->delimiter(',');
  cmd->add_option("--voxel-size", args->voxel_size_m, "Voxel size (default: the model's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--frame-step", args->frame_step, "Fuse every k-th frame of each sensor (the paper's protocol: 10)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd->add_option("--bounds", args->bounds, kBoundsHelp)->delimiter(',');
  cmd->add_option("--format", args->format, "Dataset layout")
      ->check(CLI::IsMember({"auto", "native", "7scenes", "tum", "scannet", "nyu"}))->capture_default_str();
  cmd->add_option("--tile", args->tile, "Tile size in x/y (voxels; 0: automatic from memory)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--margin", args->margin, "Tile overlap on every side (voxels)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--border", args->border,
                  "Unobserved voxels the network sees beyond the scene's faces, up to --margin (-1, the default: " +
                      std::to_string(pipeline::kObservedBoxBorder) +
                      " when the box is what the frames observed, 0 for a dataset's own box or --bounds)")
      ->check(CLI::Range(-1, 1000));
  cmd->add_flag("--split-views", args->split_views,
                "The model's sensors split each trajectory: the i-th of n fuses only the i-th of n "
                "consecutive parts of its frames (the paper's \"half\" rows)");
  cmd->add_option("--weighting", args->weighting,
                  "Sensor weights where several observe a voxel: the model's own, or hand-crafted for a "
                  "standard model: inverse-variance (1/sigma_z(D)^2 of each sensor's noise model), "
                  "inverse-depth (1/D^2)")
      ->check(CLI::IsMember({"model", "inverse-variance", "inverse-depth"}))
      ->capture_default_str();
  cmd->add_option("--threads,-j", args->threads, "Compute threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--force", args->force, "Replace --out if it exists");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->callback([args] { runReconstruct(*args, invocation()); });
}

}  // namespace semfuse::cli
