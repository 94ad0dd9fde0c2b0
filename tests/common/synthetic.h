#pragma once
/// @file Analytic test scenes: a tiny pinhole camera and depth images of simple geometry.

#include "core/camera.h"
#include "core/frame.h"

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace semfuse::test {

/// A small 80×60 camera with a 60° horizontal field of view (fx = fy ≈ 69.3 px).
inline core::PinholeIntrinsics tinyCamera() {
  core::PinholeIntrinsics K;
  K.width = 80;
  K.height = 60;
  K.fx = K.fy = 40.0 / std::tan(M_PI / 6);
  K.cx = 39.5;
  K.cy = 29.5;
  return K;
}

/// Camera-to-world pose of a camera at `eye` looking at `target` (camera y roughly along
/// world −z, i.e. world z up).
inline core::RigidTransform lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(z.dot(up)) > 0.99) up = Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d x = z.cross(up).normalized();  // right
  const Eigen::Vector3d y = z.cross(x);                // down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return core::RigidTransform(R, eye);
}

/// Depth image of the plane n·p = d (world) seen from `T_world_camera`; pixels whose ray
/// misses the plane (or hits behind the camera) are 0. Exact per pixel centre.
inline core::DepthImage planeDepth(const core::PinholeIntrinsics& K,
                                   const core::RigidTransform& T_world_camera,
                                   const Eigen::Vector3d& n_world, double d) {
  core::DepthImage depth(K.width, K.height, 1, 0.f);
  const Eigen::Vector3d n_cam = T_world_camera.rotation().transpose() * n_world;
  const double d_cam = d - n_world.dot(T_world_camera.translation());
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d ray = K.unproject(u, v, 1.0);  // z = 1
      const double denom = n_cam.dot(ray);
      if (std::abs(denom) < 1e-12) continue;
      const double z = d_cam / denom;
      if (z > 0) depth(u, v) = static_cast<float>(z);
    }
  return depth;
}

/// Depth of the axis-aligned box [lo, hi] (first hit), 0 where the ray misses it.
inline core::DepthImage boxDepth(const core::PinholeIntrinsics& K,
                                 const core::RigidTransform& T_world_camera,
                                 const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  core::DepthImage depth(K.width, K.height, 1, 0.f);
  const Eigen::Matrix3d R = T_world_camera.rotation();
  const Eigen::Vector3d o = T_world_camera.translation();
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d ray_cam = K.unproject(u, v, 1.0);
      const Eigen::Vector3d dir = R * ray_cam;  // scaled so that t is the camera depth
      double t0 = 0, t1 = 1e9;
      bool hit = true;
      for (int a = 0; a < 3 && hit; ++a) {
        if (std::abs(dir[a]) < 1e-12) {
          hit = o[a] >= lo[a] && o[a] <= hi[a];
          continue;
        }
        double ta = (lo[a] - o[a]) / dir[a], tb = (hi[a] - o[a]) / dir[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit && t0 > 0) depth(u, v) = static_cast<float>(t0);
    }
  return depth;
}

/// Several views of the box [−0.2, 0.2] × [−0.15, 0.15] × [0, 0.3] from `n` cameras around it
/// (radius 1.2 m, 0.5 m up, looking at (0, 0, 0.1)); frame i labelled i % 2 everywhere.
inline std::vector<core::Frame> boxViews(const core::PinholeIntrinsics& K, int n) {
  std::vector<core::Frame> frames;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    core::Frame f;
    f.T_world_camera = lookAt({1.2 * std::cos(a), 1.2 * std::sin(a), 0.5}, {0, 0, 0.1});
    f.depth_m = boxDepth(K, f.T_world_camera, {-0.2, -0.15, 0}, {0.2, 0.15, 0.3});
    f.labels = core::LabelImage(K.width, K.height, 1, static_cast<uint16_t>(i % 2));
    frames.push_back(std::move(f));
  }
  return frames;
}


}  // namespace semfuse::test
