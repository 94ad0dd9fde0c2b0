#pragma once
/// @file A dataset built in memory: one or more sensors of the tiny camera at the origin looking
/// along +z at a fronto-parallel wall, frames rendered analytically on load.

#include "common/synthetic.h"
#include "core/dataset.h"

#include <atomic>
#include <memory>
#include <string>

namespace semfuse::test {

/// Adds sensor `name` with `frames` identical views of the wall z = wall_z_m (labels all class
/// 0) to `ds`; every load increments *loads when given. `outlier_depth_m` > 0 replaces pixel
/// (0, 0) of frame 0 by that depth.
inline void addWallSensor(core::Dataset& ds, const std::string& name, size_t frames, double wall_z_m = 2.0,
                          std::shared_ptr<std::atomic<int>> loads = nullptr, float outlier_depth_m = 0) {
  core::SensorInfo info;
  info.name = name;
  info.model = "synthetic";
  info.intrinsics = tinyCamera();
  const core::RigidTransform pose;  // identity: camera at the origin looking along +z
  std::vector<double> stamps;
  std::vector<core::RigidTransform> poses;
  for (size_t i = 0; i < frames; ++i) stamps.push_back(0.1 * double(i)), poses.push_back(pose);
  ds.sensors.emplace_back(info, stamps, poses, [=](size_t i) {
    if (loads) ++*loads;
    core::Frame f;
    f.T_world_camera = pose;
    f.depth_m = planeDepth(info.intrinsics, pose, {0, 0, 1}, wall_z_m);
    f.labels = core::LabelImage(info.intrinsics.width, info.intrinsics.height, 1, 0);
    if (i == 0 && outlier_depth_m > 0) f.depth_m(0, 0) = outlier_depth_m;
    return f;
  });
}

/// A one-class dataset ("wall", K = 2) with sensor "cam" of `frames` views.
inline core::Dataset wallDataset(size_t frames = 3) {
  core::Dataset ds;
  ds.name = "wall";
  ds.root = "synthetic:wall";
  ds.labels.classes = {"wall"};
  addWallSensor(ds, "cam", frames);
  return ds;
}

}  // namespace semfuse::test
