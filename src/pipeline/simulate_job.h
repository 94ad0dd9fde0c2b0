#pragma once
/// @file Generated datasets written to disk (the `simulate` verb): one native dataset with
/// ground truth per room, splits.json and simulation.json (docs/simulator.md).

#include "pipeline/job_progress.h"
#include "sim/simulated_dataset.h"

#include <string>

namespace semfuse::pipeline {

/// The paper's "visible" ground truth for a generated room: 1 per ground-truth voxel that a
/// perfect sensor of `width` × `height` pixels observes from any pose of the room's trajectory
/// (every pose at the fastest sensor's rate), inside the integrator's default band of a
/// surface or in the free space in front of it — the voxels fusion can know about.
std::vector<uint8_t> visibleVoxels(const sim::SimulatedScene& scene, int width, int height);

struct SimulateReport {
  int scenes = 0;
  double simulate_and_write_seconds = 0;
  double total_seconds = 0;
};

/// Writes options.scenes rooms into `dir` (existing and empty; the caller stages it):
/// dir/scene_NNNN/ (native dataset, ground_truth.npz with its visibility mask, scene.ply; preview/ pictures with
/// `preview`), dir/splits.json and dir/simulation.json (everything but timings, so that equal
/// seeds give equal files). Progress stage: the scene name, over its frames.
SimulateReport simulateToDirectory(const sim::SimulationOptions& options, const std::string& dir,
                                   bool preview, const JobProgress& progress = {});

/// The files of `simulate --mesh` (io/user_scene.h).
struct UserScene {
  std::string mesh_path;    ///< OBJ or PLY
  std::string labels_path;  ///< class map JSON
  std::string poses_path;   ///< camera-to-world poses; empty: a generated trajectory
  bool y_up = false;        ///< the mesh's (and poses') up axis is +y instead of +z
};

/// Writes the user's scene as one dataset dir/NAME (NAME from the mesh's file name) with the
/// same files as simulateToDirectory; splits.json puts it in the test split; simulation.json
/// records the files, the up axis and every object's class. Throws core::IoError naming the
/// file at fault (mesh, map, poses) before anything is written to `dir`.
SimulateReport simulateUserSceneToDirectory(const sim::SimulationOptions& options, const UserScene& user,
                                            const std::string& dir, bool preview,
                                            const JobProgress& progress = {});

}  // namespace semfuse::pipeline
