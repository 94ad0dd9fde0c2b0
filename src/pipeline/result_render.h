#pragma once
/// @file Pictures of a result directory's meshes (what `semfuse render` and the HTML report show).

#include "core/image.h"

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace semfuse::pipeline {

/// Where the camera looks from.
struct RenderView {
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< the world's up direction (unit axis)
  int width = 960, height = 720;
  double azimuth_deg = 35, elevation_deg = 55;  ///< the overview's angles around `up`
  /// A camera at `eye` looking at `target` (world metres) instead of the overview; both or none.
  std::vector<double> eye, target;
  /// Triangles reaching above this height along `up` are dropped (to look into a room).
  double cut_above_m = std::numeric_limits<double>::infinity();
};

/// "x", "y", "z", "-x", "-y", "-z" as a unit vector; throws std::invalid_argument otherwise.
Eigen::Vector3d parseUpAxis(const std::string& axis);

/// The mesh files summary.json of result directory `dir` lists: the per-class meshes, or with
/// `tsdf` the TSDF surface (semfuse fuse). Throws core::IoError for a missing summary.
std::vector<std::string> resultMeshFiles(const std::string& dir, bool tsdf);

/// Renders PLY files (vertex colours) seen as `view` says. Throws std::invalid_argument when
/// there is nothing to render and core::IoError for an unreadable file.
core::ColorImage renderMeshFiles(const std::vector<std::string>& files, const RenderView& view);

}  // namespace semfuse::pipeline
