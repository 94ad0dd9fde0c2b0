#pragma once
/// @file A sensor: a named stream of frames with its own intrinsics, resolution and rate.

#include "core/camera.h"
#include "core/frame.h"
#include "core/pose.h"

#include <functional>
#include <string>
#include <vector>

namespace semfuse::core {

struct SensorInfo {
  std::string name;              ///< unique within a dataset, e.g. "kinect", "stereo-sgbm"
  std::string model;             ///< what produced the depth ("kinect", "stereo-sgbm", "real", …)
  PinholeIntrinsics intrinsics;  ///< of the depth image (and of the registered images)
  double frame_rate_hz = 30;
  double stereo_baseline_m = 0;  ///< > 0 for stereo sensors (right_intensity present)
};

/// Frames are loaded lazily, one at a time, so that long sequences need not fit in memory;
/// poses and timestamps are known up front (for bounds, culling and progress).
class SensorStream {
 public:
  /// Must be safe to call concurrently for different frames (frames are prefetched and
  /// decoded in parallel).
  using Loader = std::function<Frame(size_t index)>;

  SensorStream() = default;
  SensorStream(SensorInfo info, std::vector<double> timestamps_s,
               std::vector<RigidTransform> poses, Loader loader)
      : info_(std::move(info)), timestamps_s_(std::move(timestamps_s)),
        poses_(std::move(poses)), loader_(std::move(loader)) {}

  const SensorInfo& info() const { return info_; }
  SensorInfo& info() { return info_; }
  size_t size() const { return poses_.size(); }
  double timestamp(size_t i) const { return timestamps_s_.at(i); }
  const RigidTransform& pose(size_t i) const { return poses_.at(i); }
  /// Loads frame i (reads files). Throws core::IoError naming the file on failure, and
  /// std::invalid_argument if the frame is invalid (validateFrame).
  Frame load(size_t i) const;
  /// A copy whose frames pass through `f` after loading (same poses and timestamps).
  SensorStream transformed(std::function<Frame(Frame)> f) const {
    SensorStream s = *this;
    s.loader_ = [loader = loader_, f = std::move(f)](size_t i) { return f(loader(i)); };
    return s;
  }

 private:
  SensorInfo info_;
  std::vector<double> timestamps_s_;
  std::vector<RigidTransform> poses_;
  Loader loader_;
};

}  // namespace semfuse::core
