#pragma once
/// @file Camera paths through the free space of a room.

#include "core/pose.h"
#include "sim/renderer.h"
#include "sim/scene.h"

#include <vector>

namespace semfuse::sim {

struct TrajectoryOptions {
  int num_poses = 100;
  double duration_s = 10;               ///< poses are spread evenly over this time
  double min_height_m = 1.2, max_height_m = 1.8;  ///< above the scene's floor_z_m
  double min_clearance_m = 0.4;         ///< from any geometry (checked by ray casting)
  /// Pitch range (degrees, + up) of the view directions drawn where the camera looks at walls
  /// rather than furniture; hand-held scans look up at the ceiling and down at the floor. The
  /// camera's pitch is kept within [min − 20°, max + 10°] (and ±80°).
  double min_pitch_deg = -35, max_pitch_deg = 35;
};

/// A smooth walk through the room's free space at 1.2–1.8 m height (a closed spline through
/// random collision-free waypoints), looking at furniture and walls (look-at targets drawn
/// from the scene's solids, smoothly interpolated), never inside geometry. Camera frame: x
/// right, y down, z forward; camera-to-world poses. Deterministic for a seed.
std::vector<core::RigidTransform> generateTrajectory(const Scene& scene, const Renderer& renderer,
                                                     uint64_t seed,
                                                     const TrajectoryOptions& options = {});

}  // namespace semfuse::sim
