#include "dataset_arg.h"

#include "core/grid.h"
#include "io/dataset_reader.h"
#include "sim/box_scene.h"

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
  try {
    return core::boxFromCorners(bounds);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--bounds: ") + e.what());
  }
}

}  // namespace semfuse::cli
