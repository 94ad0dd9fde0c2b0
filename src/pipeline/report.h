#pragma once
/// @file The HTML report of a result directory: index.html beside the outputs of `fuse` or
/// `reconstruct`, a page that opens from disk without a server (docs/outputs.md).

#include <string>

namespace semfuse::pipeline {

/// Renders the class meshes of result directory `dir` (report_classes.png) and writes
/// dir/index.html: what was run, the render with the class legend (colour, name, voxels), the
/// metrics of dir/metrics.json when `semfuse eval` wrote them, the confidence slices with their
/// colour scale, and links to every mesh and volume file. Replaces an earlier report (written to
/// a temporary name, then renamed). Returns the page's path. Throws core::IoError for a missing
/// or malformed summary.json.
std::string writeReport(const std::string& dir);

}  // namespace semfuse::pipeline
