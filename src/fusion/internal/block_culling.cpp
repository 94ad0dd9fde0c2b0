#include "fusion/internal/block_culling.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace semfuse::fusion::internal {

BlockCuller::BlockCuller(const core::Grid& grid, const core::DepthImage& depth_m,
                         const core::PinholeIntrinsics& K, const core::RigidTransform& T_camera_world,
                         float band_m, float min_depth_m, float max_depth_m, bool need_free)
    : BlockCuller(grid, std::make_shared<const DepthTiles>(depth_m, min_depth_m, max_depth_m), K, T_camera_world,
                  band_m, min_depth_m, need_free) {}

BlockCuller::BlockCuller(const core::Grid& grid, std::shared_ptr<const DepthTiles> tiles,
                         const core::PinholeIntrinsics& K, const core::RigidTransform& T_camera_world,
                         float band_m, float min_depth_m, bool need_free)
    : grid_(grid), K_(K), tiles_(std::move(tiles)),
      nb_((grid.dims.array() + kBlock - 1) / kBlock), band_(band_m), min_depth_(min_depth_m),
      need_free_(need_free) {
  const Eigen::Matrix3d& R = T_camera_world.rotation();
  const Eigen::Vector3d& t = T_camera_world.translation();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T_[4 * r + c] = R(r, c);
    T_[4 * r + 3] = t(r);
  }
}

BlockCuller::Reach BlockCuller::reach(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const {
  // Camera-frame z range and image footprint of the box's voxel centres. Perspective maps
  // segments to segments, so the projected corners bound the projection of the whole box.
  // The first corner is transformed, the others stepped from it along the box's edges in the
  // camera frame (three additions instead of a transform each), and each corner divides once.
  const double* T = T_;
  const Eigen::Vector3d p0 = grid_.voxelCenter(lo.x(), lo.y(), lo.z());
  const Eigen::Vector3d c0(T[0] * p0.x() + T[1] * p0.y() + T[2] * p0.z() + T[3],
                           T[4] * p0.x() + T[5] * p0.y() + T[6] * p0.z() + T[7],
                           T[8] * p0.x() + T[9] * p0.y() + T[10] * p0.z() + T[11]);
  const double vs = grid_.voxel_size_m;
  const Eigen::Vector3d ex = Eigen::Vector3d(T[0], T[4], T[8]) * (vs * (hi.x() - 1 - lo.x()));
  const Eigen::Vector3d ey = Eigen::Vector3d(T[1], T[5], T[9]) * (vs * (hi.y() - 1 - lo.y()));
  const Eigen::Vector3d ez = Eigen::Vector3d(T[2], T[6], T[10]) * (vs * (hi.z() - 1 - lo.z()));
  // The eight corners side by side, without branches, so that the loop vectorises (one
  // 8-wide vector of doubles per coordinate); corners before the near limit take no part in the
  // footprint.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double fx = K_.fx, fy = K_.fy, cx = K_.cx, cy = K_.cy, near = min_depth_;
  double zmin = kInf, zmax = -kInf, umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
  int behind = 0;
#pragma omp simd reduction(min : zmin, umin, vmin) reduction(max : zmax, umax, vmax) reduction(| : behind)
  for (int c = 0; c < 8; ++c) {
    const double bx = c & 1, by = (c >> 1) & 1, bz = (c >> 2) & 1;
    // Adding the zero steps is exact: the same corners as stepping along the edges.
    const double x = c0.x() + bx * ex.x() + by * ey.x() + bz * ez.x();
    const double y = c0.y() + bx * ex.y() + by * ey.y() + bz * ez.y();
    const double z = c0.z() + bx * ex.z() + by * ey.z() + bz * ez.z();
    zmin = z < zmin ? z : zmin;
    zmax = z > zmax ? z : zmax;
    const bool in_front = z >= near;
    behind |= !in_front;
    const double inv_z = 1.0 / (in_front ? z : 1.0);
    const double u = fx * x * inv_z + cx, v = fy * y * inv_z + cy;
    umin = in_front && u < umin ? u : umin;
    umax = in_front && u > umax ? u : umax;
    vmin = in_front && v < vmin ? v : vmin;
    vmax = in_front && v > vmax ? v : vmax;
  }
  if (zmax < min_depth_) return {};
  const int w = K_.width, h = K_.height;
  int u0 = 0, u1 = w - 1, v0 = 0, v1 = h - 1;
  if (!behind) {  // a box straddling the camera plane keeps the whole image
    // One pixel of slack: the voxel loops project in single precision.
    u0 = std::max(0, static_cast<int>(std::floor(umin + 0.5)) - 1);
    u1 = std::min(w - 1, static_cast<int>(std::floor(umax + 0.5)) + 1);
    v0 = std::max(0, static_cast<int>(std::floor(vmin + 0.5)) - 1);
    v1 = std::min(h - 1, static_cast<int>(std::floor(vmax + 0.5)) + 1);
    if (u0 > u1 || v0 > v1) return {};
  }
  float dmin, dmax;
  if (!tiles_->range(u0, v0, u1, v1, &dmin, &dmax)) return {};
  const double slack = band_ + 1e-3;  // single-precision voxel loops, see above
  Reach r;
  r.band = zmax >= dmin - slack && zmin <= dmax + slack;
  r.free = zmin < dmax - band_ + 1e-3;
  return r;
}

}  // namespace semfuse::fusion::internal
