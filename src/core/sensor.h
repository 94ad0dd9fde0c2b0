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

/// Which of a frame's optional images a consumer needs; readers skip decoding the others. Depth,
/// labels and label probabilities always load. Decoding costs more than integrating, and a plain
/// fusion reads neither the intensity images (only the sensor features do) nor the simulator's
/// outlier masks.
struct FrameParts {
  bool images = true;        ///< intensity, colour and the right image of a stereo pair
  bool outlier_mask = true;  ///< the simulator's ground-truth outlier mask

  static FrameParts all() { return {}; }
  /// What fusion reads: the images only for the sensor features.
  static FrameParts forFusion(bool features) { return {features, false}; }
};

/// Frames are loaded lazily, one at a time, so that long sequences need not fit in memory;
/// poses and timestamps are known up front (for bounds, culling and progress).
class SensorStream {
 public:
  /// Must be safe to call concurrently for different frames (frames are prefetched and
  /// decoded in parallel). It may return parts that were not asked for.
  using Loader = std::function<Frame(size_t index, const FrameParts& parts)>;
  /// A loader that decodes everything whatever is asked.
  using SimpleLoader = std::function<Frame(size_t index)>;

  SensorStream() = default;
  SensorStream(SensorInfo info, std::vector<double> timestamps_s,
               std::vector<RigidTransform> poses, Loader loader)
      : info_(std::move(info)), timestamps_s_(std::move(timestamps_s)),
        poses_(std::move(poses)), loader_(std::move(loader)) {}
  SensorStream(SensorInfo info, std::vector<double> timestamps_s,
               std::vector<RigidTransform> poses, SimpleLoader loader)
      : SensorStream(std::move(info), std::move(timestamps_s), std::move(poses),
                     Loader([loader = std::move(loader)](size_t i, const FrameParts&) { return loader(i); })) {}

  const SensorInfo& info() const { return info_; }
  SensorInfo& info() { return info_; }
  size_t size() const { return poses_.size(); }
  double timestamp(size_t i) const { return timestamps_s_.at(i); }
  const RigidTransform& pose(size_t i) const { return poses_.at(i); }
  /// Loads frame i (reads files). Throws core::IoError naming the file on failure, and
  /// std::invalid_argument if the frame is invalid (validateFrame).
  Frame load(size_t i, const FrameParts& parts = FrameParts::all()) const;
  /// A copy whose frames pass through `f` after loading (same poses and timestamps).
  SensorStream transformed(std::function<Frame(Frame)> f) const {
    SensorStream s = *this;
    s.loader_ = [loader = loader_, f = std::move(f)](size_t i, const FrameParts& parts) {
      return f(loader(i, parts));
    };
    return s;
  }

 private:
  SensorInfo info_;
  std::vector<double> timestamps_s_;
  std::vector<RigidTransform> poses_;
  Loader loader_;
};

}  // namespace semfuse::core
