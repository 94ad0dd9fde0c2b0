// `semfuse fuse`: classic semantic multi-sensor TSDF fusion of a dataset (no network).
#include "commands.h"
#include "dataset_arg.h"
#include "progress.h"

#include "core/atomic_file.h"
#include "core/timer.h"
#include "pipeline/fuse_job.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <omp.h>
#include <sstream>

namespace semfuse::cli {

namespace {

struct FuseArgs {
  std::string dataset = "builtin:room";
  std::string format = "auto";
  std::string out;
  double voxel_size_m = 0.05;
  double band_voxels = 2.0;
  double max_depth_m = 0;
  int frame_step = 1;
  bool split_views = false;
  std::vector<std::string> sensors;
  std::vector<double> bounds;
  int threads = 0;
  bool force = false;
  bool quiet = false;
  bool features = false;
};

void runFuse(const FuseArgs& a, const std::string& command_line) {
  const core::Stopwatch clock;
  if (a.threads > 0) omp_set_num_threads(a.threads);
  const auto bounds = boundsArg(a.bounds);
  // Refuse early, before any work, if the output exists and --force is not given.
  core::StagingDirectory staging(a.out, a.force);

  const core::Dataset dataset = openDatasetArg(a.dataset, a.format);
  fusion::DatasetFusionOptions opt;
  opt.voxel_size_m = a.voxel_size_m;
  opt.sensors = a.sensors;
  opt.integrator.band_voxels = a.band_voxels;
  opt.integrator.max_depth_m = a.max_depth_m;
  opt.features = a.features;
  opt.frame_step = a.frame_step;
  if (a.split_views) {
    if (a.sensors.size() < 2) throw std::invalid_argument("--split-views needs two or more --sensors");
    opt.split_views = a.sensors;
  }
  opt.bounds_m = bounds;
  if (!a.quiet)
    std::fprintf(stderr, "semfuse fuse: %s (%zu sensor(s), K = %d)\n", dataset.root.c_str(),
                 dataset.sensors.size(), dataset.labels.numLabels());
  TerminalProgress progress(!a.quiet);
  const pipeline::FuseReport report = pipeline::fuseToDirectory(
      dataset, opt, {command_line, a.format}, staging.path().string(), progress.callbacks());
  staging.commit();
  if (!a.quiet)
    std::fprintf(stderr, "wrote %s: %s%zu mesh(es), summary.json, index.html (%.2f s)\n", a.out.c_str(),
                 report.dense_outputs ? "volumes.npz, " : "", report.meshes, clock.seconds());
}

}  // namespace

void registerFuseCommand(CLI::App& app) {
  auto args = std::make_shared<FuseArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fuse", "Classic semantic multi-sensor TSDF fusion (no network): per-sensor data terms, "
              "their uniform average, argmin labels, meshes");
  cmd->footer(R"(Outputs (in --out): volumes.npz (tsdf, weight, labels, data_term and per-sensor
volumes, NumPy order [z, y, x(, label)]), mesh_tsdf.ply, one watertight mesh_<class>.ply per
class, summary.json, index.html. Fusion is sparse (8^3 voxel blocks where the frames put data)
and unbounded unless --bounds or the dataset gives a box: nothing observed is cut off. A scene
whose dense grid would not fit in half the memory gets mesh_tsdf.ply (meshed from the blocks)
and the summary only. See docs/outputs.md.

Examples:
  semfuse fuse --out out/room                                  # built-in analytic room
  semfuse fuse --dataset ../shared/data/7scenes-50 --voxel-size 0.02 --out out/7scenes
  semfuse fuse --dataset scans/scene0000_00.sens --format scannet --out out/scannet
  semfuse fuse --dataset sim/scene_0000 --sensors kinect,stereo-sgbm --out out/sim0
  semfuse fuse --dataset tum/rgbd_dataset_freiburg1_desk --bounds -2,-2,-1,2,2,2 --out out/tum
  semfuse fuse --dataset sim/floor/scene_0000 --voxel-size 0.02 --out out/floor  # a 25 m floor)");
  cmd->add_option("--dataset,-d", args->dataset,
                  "Dataset directory (native, 7-Scenes, TUM, ScanNet export), a ScanNet .sens "
                  "file, or builtin:room")
      ->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist unless --force)")
      ->required();
  cmd->add_option("--voxel-size", args->voxel_size_m, "Voxel size in metres")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--band", args->band_voxels, "Band half-width δ in voxels")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--sensors", args->sensors, "Comma-separated sensor names (default: all)")
      ->delimiter(',');
  cmd->add_option("--format", args->format, "Dataset layout")
      ->check(CLI::IsMember({"auto", "native", "7scenes", "tum", "scannet", "nyu"}))
      ->capture_default_str();
  cmd->add_option("--bounds", args->bounds, kBoundsHelp)->delimiter(',');
  cmd->add_option("--frame-step", args->frame_step, "Fuse every k-th frame of each sensor (the paper's protocol: 10)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd->add_flag("--split-views", args->split_views,
                "The --sensors split each trajectory: the i-th of n fuses only the i-th of n consecutive "
                "parts of its frames (the paper's \"half\" rows)");
  cmd->add_option("--max-depth", args->max_depth_m, "Ignore depth beyond this (metres, 0 = no limit)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--features", args->features,
                "Also extract the 15 per-voxel sensor features (sensor_<name>_features in volumes.npz)");
  cmd->add_flag("--force", args->force, "Replace --out if it exists");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->callback([args, cmd] {
    std::string line = "semfuse fuse --dataset " + args->dataset + " --out " + args->out;
    std::ostringstream extra;
    extra << " --voxel-size " << args->voxel_size_m << " --band " << args->band_voxels;
    if (args->frame_step != 1) extra << " --frame-step " << args->frame_step;
    if (args->split_views) extra << " --split-views";
    runFuse(*args, line + extra.str());
  });
}

}  // namespace semfuse::cli
