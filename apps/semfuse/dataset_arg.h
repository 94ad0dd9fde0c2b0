#pragma once
/// @file The --dataset / --format arguments shared by the verbs that read datasets.

#include "core/dataset.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::cli {

/// "builtin:room" is the embedded analytic scene (sim::demoDataset); anything else is a path
/// opened with io::openDataset in the given format ("auto", "native", "7scenes", "tum",
/// "scannet").
core::Dataset openDatasetArg(const std::string& dataset, const std::string& format);

/// The --bounds argument (xmin,ymin,zmin,xmax,ymax,zmax in world metres) as min / max corners
/// (core::boxFromCorners); none when it was not given. Errors name --bounds.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boundsArg(const std::vector<double>& bounds);

/// The help text of --bounds, shared by the verbs that take it.
extern const char* const kBoundsHelp;

}  // namespace semfuse::cli
