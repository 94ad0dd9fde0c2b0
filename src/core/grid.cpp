#include "core/grid.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace semfuse::core {

std::pair<Eigen::Vector3d, Eigen::Vector3d> boxFromCorners(const std::vector<double>& v) {
  if (v.size() != 6) throw std::invalid_argument("a box takes 6 numbers: xmin,ymin,zmin,xmax,ymax,zmax");
  const Eigen::Vector3d lo(v[0], v[1], v[2]), hi(v[3], v[4], v[5]);
  if (!lo.allFinite() || !hi.allFinite() || !(lo.array() < hi.array()).all())
    throw std::invalid_argument("a box needs every min finite and below its max (xmin,ymin,zmin,xmax,ymax,zmax)");
  return {lo, hi};
}

Grid Grid::fromBounds(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                      double voxel_size_m) {
  if (!(voxel_size_m > 0) || !std::isfinite(voxel_size_m))
    throw std::invalid_argument("Grid::fromBounds: voxel size must be positive, got " +
                                std::to_string(voxel_size_m));
  if (!min_m.allFinite() || !max_m.allFinite() || (max_m - min_m).minCoeff() <= 0)
    throw std::invalid_argument("Grid::fromBounds: bounds must be finite with max > min");
  Grid g;
  g.voxel_size_m = voxel_size_m;
  for (int a = 0; a < 3; ++a) {
    const double n = std::ceil((max_m[a] - min_m[a]) / voxel_size_m - 1e-9);
    if (n > 1e6) throw std::invalid_argument("Grid::fromBounds: more than 1e6 voxels along an axis");
    g.dims[a] = std::max(1, static_cast<int>(n));
  }
  g.origin_m = min_m + Eigen::Vector3d::Constant(0.5 * voxel_size_m);
  return g;
}

Eigen::Vector3i Grid::coords(int64_t index) const {
  const int64_t nx = dims.x(), ny = dims.y();
  return {static_cast<int>(index % nx), static_cast<int>((index / nx) % ny),
          static_cast<int>(index / (nx * ny))};
}

void Grid::validate(const std::string& what) const {
  if (!(voxel_size_m > 0) || !std::isfinite(voxel_size_m))
    throw std::invalid_argument(what + ": voxel size must be positive and finite, got " +
                                std::to_string(voxel_size_m));
  if (dims.minCoeff() <= 0) throw std::invalid_argument(what + ": grid has no voxels");
  if (!origin_m.allFinite()) throw std::invalid_argument(what + ": grid origin is not finite");
}

std::string Grid::describe() const {
  std::ostringstream s;
  s << dims.x() << "x" << dims.y() << "x" << dims.z() << " voxels of " << voxel_size_m
    << " m, origin (" << origin_m.x() << ", " << origin_m.y() << ", " << origin_m.z() << ")";
  return s.str();
}

}  // namespace semfuse::core
