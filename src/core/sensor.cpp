#include "core/sensor.h"

#include <stdexcept>

namespace semfuse::core {

Frame SensorStream::load(size_t i, const FrameParts& parts) const {
  if (i >= size())
    throw std::out_of_range("sensor '" + info_.name + "': frame " + std::to_string(i) +
                            " out of range (" + std::to_string(size()) + " frames)");
  Frame f = loader_(i, parts);
  f.timestamp_s = timestamps_s_[i];
  f.T_world_camera = poses_[i];
  validateFrame(f, info_.intrinsics.width, info_.intrinsics.height,
                "sensor '" + info_.name + "' frame " + std::to_string(i));
  return f;
}

}  // namespace semfuse::core
