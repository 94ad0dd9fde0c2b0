// `semfuse simulate`: generated labelled rooms observed by simulated sensors, written as
// native datasets with ground truth, a split file and optional preview pictures.
#include "commands.h"
#include "progress.h"

#include "core/atomic_file.h"
#include "pipeline/simulate_job.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

namespace semfuse::cli {

namespace {

struct SimulateArgs {
  sim::SimulationOptions options;
  std::vector<double> pitch_deg = {options.min_pitch_deg, options.max_pitch_deg};
  pipeline::UserScene user;
  std::string up = "z";
  std::string floor = "1x1";
  bool frames_given = false;
  std::string out;
  bool preview = false;
  bool force = false;
  bool quiet = false;
};

void runSimulate(SimulateArgs a) {
  if (a.pitch_deg.size() != 2) throw std::invalid_argument("--pitch takes two angles: MIN,MAX (degrees)");
  a.options.min_pitch_deg = a.pitch_deg[0];
  a.options.max_pitch_deg = a.pitch_deg[1];
  {
    const size_t x = a.floor.find('x');
    size_t n0 = 0, n1 = 0;
    try {
      if (x == std::string::npos) throw std::invalid_argument("");
      a.options.floor_rows = std::stoi(a.floor.substr(0, x), &n0);
      a.options.floor_cols = std::stoi(a.floor.substr(x + 1), &n1);
    } catch (const std::exception&) {
      n0 = 0;
    }
    if (n0 != x || x + 1 + n1 != a.floor.size())
      throw std::invalid_argument("--floor takes ROWSxCOLS, e.g. 4x4 (got '" + a.floor + "')");
  }
  const bool mesh = !a.user.mesh_path.empty();
  if (mesh != !a.user.labels_path.empty())
    throw std::invalid_argument("--mesh and --labels go together: the map classes the mesh's objects");
  if (!mesh && !a.user.poses_path.empty()) throw std::invalid_argument("--poses needs --mesh");
  if (!mesh && a.up != "z") throw std::invalid_argument("--up needs --mesh");
  if (mesh && a.floor != "1x1") throw std::invalid_argument("--floor and --mesh exclude each other");
  if (!a.user.poses_path.empty() && a.frames_given)
    throw std::invalid_argument("--frames and --poses exclude each other: the poses file sets the frames");
  a.user.y_up = a.up == "y";
  // Reject bad options before touching --out.
  a.options.validate();
  sim::sensorSpecs(a.options);
  core::StagingDirectory staging(a.out, a.force);
  TerminalProgress progress(!a.quiet);
  const pipeline::SimulateReport r =
      mesh ? pipeline::simulateUserSceneToDirectory(a.options, a.user, staging.path().string(), a.preview,
                                                     progress.callbacks())
           : pipeline::simulateToDirectory(a.options, staging.path().string(), a.preview, progress.callbacks());
  staging.commit();
  if (!a.quiet)
    std::fprintf(stderr, "wrote %d scene(s) to %s in %.1f s (simulate + write %.1f s)\n", r.scenes,
                 a.out.c_str(), r.total_seconds, r.simulate_and_write_seconds);
}

}  // namespace

void registerSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate", "Generate labelled rooms observed by simulated depth sensors (native datasets)");
  cmd->footer(R"(Sensors: perfect, kinect, noisy-kinect, stereo-bm, stereo-sgbm, stereo-net, mono, tof,
each as MODEL[:WIDTHxHEIGHT][@HZ]. The trajectory is sampled at the fastest sensor's rate;
--frames counts its frames, slower sensors see every n-th pose.
Output: OUT/scene_NNNN/ (native dataset with ground_truth.npz, scene.ply, preview/ with
--preview), OUT/splits.json, OUT/simulation.json. Deterministic for a seed. ground_truth.npz also
holds `visible`: the voxels a perfect sensor sees from every pose of the trajectory, the ground
truth of the paper's protocol (fuse the inputs with --frame-step 10). See docs/simulator.md.

Examples:
  semfuse simulate --scenes 1 --frames 60 --sensors perfect --preview --out sim/one
  semfuse simulate --scenes 20 --seed 7 --sensors kinect,stereo-sgbm@15 --frames 100 --out sim/train
  semfuse simulate --scenes 5 --sensors kinect:640x480,noisy-kinect:640x480 --out sim/scannet-like
  semfuse simulate --scenes 2 --pitch -20,10 --out sim/level-views
  semfuse simulate --scenes 1 --floor 4x4 --sensors kinect:640x480 --frames 150 --out sim/floor
  semfuse simulate --mesh room.obj --labels classes.json --sensors kinect,stereo-sgbm --out sim/mine
  semfuse simulate --mesh room.obj --labels classes.json --poses poses.txt --up y --out sim/mine

Your own scene (--mesh): an OBJ whose objects/groups (o, g) or a PLY whose id property
(object_id, label, ...) name the objects; --labels maps names to classes:
  {"classes": ["ceiling", "floor", ...],          (optional, default SSCNet's 11)
   "rules": [{"pattern": "chair*", "class": "chair"}, {"pattern": "wall*", "class": "wall"}],
   "default": "objects"}                            (optional: unmatched names are an error)
Patterns are shell globs, case-insensitive, first match wins. Units: metres. Closed objects are
filled in the ground truth, open surfaces label the voxels they cut; the air (free space) is the
mesh's bounding box. Without --poses the camera walks a generated loop 1.2-1.8 m above the
mesh's lowest point; --poses takes one camera-to-world pose per line (16 or 12 numbers,
row-major; camera x right, y down, z forward). See docs/simulator.md.)");
  cmd->add_option("--scenes,-n", args->options.scenes, "Number of rooms")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--seed,-s", args->options.seed, "Seed of every random choice")->capture_default_str();
  cmd->add_option("--sensors", args->options.sensors, "Comma-separated sensors (see below)")->delimiter(',')->capture_default_str();
  cmd->add_option("--frames,-f", args->options.frames, "Frames of the fastest sensor per scene")
      ->check(CLI::Range(1, 100000))->capture_default_str()->each([args](const std::string&) { args->frames_given = true; });
  cmd->add_option("--width", args->options.width, "Default image width")->check(CLI::Range(16, 4096))->capture_default_str();
  cmd->add_option("--height", args->options.height, "Default image height")->check(CLI::Range(16, 4096))->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist unless --force)")->required();
  cmd->add_option("--voxel-size", args->options.voxel_size_m, "Ground-truth voxel size (m)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--split", args->options.split, "Train,val,test fractions")->delimiter(',')->capture_default_str();
  cmd->add_option("--pitch", args->pitch_deg, "Pitch range MIN,MAX of the wall views (degrees, + up)")
      ->delimiter(',')->capture_default_str();
  cmd->add_option("--floor", args->floor,
                  "Rooms per scene, ROWSxCOLS side by side (a floor of rooms walked room by room, --frames each)")
      ->capture_default_str();
  cmd->add_option("--mesh", args->user.mesh_path, "Simulate your own scene: an OBJ or PLY mesh (metres)")->check(CLI::ExistingFile);
  cmd->add_option("--labels", args->user.labels_path, "With --mesh: JSON map of object names to classes")->check(CLI::ExistingFile);
  cmd->add_option("--poses", args->user.poses_path, "With --mesh: camera-to-world poses, one per line")->check(CLI::ExistingFile);
  cmd->add_option("--up", args->up, "With --mesh: the mesh's up axis")->check(CLI::IsMember({"z", "y"}))->capture_default_str();
  cmd->add_flag("--preview", args->preview, "Write preview pictures per scene");
  cmd->add_flag("--force", args->force, "Replace --out if it exists");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->callback([args] { runSimulate(*args); });
}

}  // namespace semfuse::cli
