#pragma once
/// @file Classic fusion of a dataset into a result directory (the `fuse` verb): per-sensor data
/// terms and TSDFs, their uniform average, argmin labels, meshes, summary (docs/outputs.md).

#include "core/dataset.h"
#include "core/grid.h"
#include "fusion/dataset_fusion.h"
#include "pipeline/job_progress.h"

#include <string>

namespace semfuse::pipeline {

/// What the summary records about how the job was asked for.
struct JobInfo {
  std::string command_line;
  std::string dataset_format = "auto";  ///< as given (--format)
};

struct FuseReport {
  core::Grid grid;
  size_t meshes = 0;
  bool dense_outputs = true;  ///< volumes.npz and the class meshes were written (the grid fit)
};

/// Fuses `dataset` with `options` and writes volumes.npz, mesh_tsdf.ply, one mesh_<class>.ply
/// per class present and summary.json into `dir` (an existing, empty directory; the caller
/// stages it). Errors as fusion::fuseDataset, and core::IoError naming a file not written.
FuseReport fuseToDirectory(const core::Dataset& dataset, const fusion::DatasetFusionOptions& options,
                           const JobInfo& info, const std::string& dir,
                           const JobProgress& progress = {});

}  // namespace semfuse::pipeline
