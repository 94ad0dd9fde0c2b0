#include "dataset_arg.h"

#include "io/dataset_reader.h"
#include "sim/box_scene.h"

#include <cmath>
#include <stdexcept>

namespace semfuse::cli {

core::Dataset openDatasetArg(const std::string& dataset, const std::string& format) {
  if (dataset == "builtin:room") return sim::demoDataset();
  return io::openDataset(dataset, io::parseDatasetFormat(format));
}

const char* const kBoundsHelp =
    "Scene box xmin,ymin,zmin,xmax,ymax,zmax in world metres (default: the dataset's, else "
    "unbounded: the box of everything the frames observe)";

std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boundsArg(const std::vector<double>& bounds) {
  if (bounds.empty()) return std::nullopt;
  if (bounds.size() != 6) throw std::invalid_argument("--bounds takes 6 numbers: xmin,ymin,zmin,xmax,ymax,zmax");
  const Eigen::Vector3d lo(bounds[0], bounds[1], bounds[2]), hi(bounds[3], bounds[4], bounds[5]);
  if (!lo.allFinite() || !hi.allFinite() || !(lo.array() < hi.array()).all())
    throw std::invalid_argument("--bounds: every min must be finite and below its max (xmin,ymin,zmin,xmax,ymax,zmax)");
  return std::make_pair(lo, hi);
}

}  // namespace semfuse::cli
