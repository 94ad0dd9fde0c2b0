#pragma once
/// @file Dense axis-aligned voxel grids and their world↔voxel transforms (docs/method.md §2).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::core {

/// An axis-aligned voxel grid. Voxel (i, j, k) has its centre at origin_m + voxel_size_m·(i,j,k);
/// dense storage is x fastest: linear index = i + nx·(j + ny·k). Saved to NumPy as [z, y, x].
struct Grid {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  ///< world position of voxel (0,0,0)'s centre
  double voxel_size_m = 0.05;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  ///< (nx, ny, nz)

  /// Smallest grid of the given voxel size whose voxels cover the box [min_m, max_m].
  static Grid fromBounds(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                         double voxel_size_m);

  int64_t numVoxels() const { return int64_t(dims.x()) * dims.y() * dims.z(); }
  int64_t index(int i, int j, int k) const { return i + int64_t(dims.x()) * (j + int64_t(dims.y()) * k); }
  Eigen::Vector3i coords(int64_t index) const;
  bool contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < dims.x() && j < dims.y() && k < dims.z();
  }
  Eigen::Vector3d voxelCenter(int i, int j, int k) const {
    return origin_m + voxel_size_m * Eigen::Vector3d(i, j, k);
  }
  /// Continuous voxel coordinates of a world point (voxel centres at integers).
  Eigen::Vector3d worldToVoxel(const Eigen::Vector3d& p_world) const {
    return (p_world - origin_m) / voxel_size_m;
  }
  /// The z-slices [z0, z0 + nz) as a grid of their own (the same voxel centres).
  Grid zSlab(int z0, int nz) const {
    Grid g = *this;
    g.origin_m.z() += voxel_size_m * z0;
    g.dims.z() = nz;
    return g;
  }
  Eigen::Vector3d minCorner() const { return origin_m - Eigen::Vector3d::Constant(0.5 * voxel_size_m); }
  Eigen::Vector3d maxCorner() const { return minCorner() + voxel_size_m * dims.cast<double>(); }

  /// Throws std::invalid_argument (naming `what`) for a non-positive or non-finite voxel size,
  /// empty dims or a non-finite origin.
  void validate(const std::string& what) const;
  bool operator==(const Grid& o) const {
    return origin_m == o.origin_m && voxel_size_m == o.voxel_size_m && dims == o.dims;
  }
  std::string describe() const;  ///< "nx×ny×nz at 0.05 m, origin (x, y, z)"
};

/// A scene box given as (xmin, ymin, zmin, xmax, ymax, zmax) world metres, as min / max corners.
/// Throws std::invalid_argument unless it is 6 finite numbers with each min below its max.
std::pair<Eigen::Vector3d, Eigen::Vector3d> boxFromCorners(const std::vector<double>& v);

}  // namespace semfuse::core
