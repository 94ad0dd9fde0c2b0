#pragma once
/// @file Generated datasets written to disk (the `simulate` verb): one native dataset with
/// ground truth per room, splits.json and simulation.json (docs/simulator.md).

#include "pipeline/job_progress.h"
#include "sim/simulated_dataset.h"

#include <string>

namespace semfuse::pipeline {

struct SimulateReport {
  int scenes = 0;
  double simulate_and_write_seconds = 0;
  double total_seconds = 0;
};

/// Writes options.scenes rooms into `dir` (existing and empty; the caller stages it):
/// dir/scene_NNNN/ (native dataset, ground_truth.npz, scene.ply; preview/ pictures with
/// `preview`), dir/splits.json and dir/simulation.json (everything but timings, so that equal
/// seeds give equal files). Progress stage: the scene name, over its frames.
SimulateReport simulateToDirectory(const sim::SimulationOptions& options, const std::string& dir,
                                   bool preview, const JobProgress& progress = {});

}  // namespace semfuse::pipeline
