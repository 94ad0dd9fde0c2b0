#include "io/internal/reader_util.h"

#include <cmath>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "io/image_io.h"
#include "io/internal/text.h"

namespace semfuse::io::internal {

void attachColor(core::Frame& frame, const core::ColorImage& color, int width, int height) {
  if (color.width() != width || color.height() != height)
    frame.color = resizeNearest(color, width, height);
  else
    frame.color = color;
  frame.intensity = toGray(frame.color);
}

core::SensorStream makeRgbdFileStream(const std::string& name,
                                      const core::PinholeIntrinsics& intrinsics,
                                      double frame_rate_hz, double depth_scale,
                                      std::vector<double> timestamps,
                                      std::vector<core::RigidTransform> poses,
                                      std::vector<RgbdFrameFiles> files) {
  core::SensorInfo info;
  info.name = name;
  info.model = "real";
  info.intrinsics = intrinsics;
  info.frame_rate_hz = frame_rate_hz;
  auto shared = std::make_shared<const std::vector<RgbdFrameFiles>>(std::move(files));
  const int w = intrinsics.width, h = intrinsics.height;
  core::SensorStream::Loader loader = [shared, w, h, depth_scale](size_t i,
                                                                   const core::FrameParts& parts) {
    const RgbdFrameFiles& f = shared->at(i);
    core::Frame frame;
    frame.depth_m = readDepthPng(f.depth, depth_scale, w, h);
    if (parts.images && !f.color.empty()) attachColor(frame, readColorImage(f.color), w, h);
    return frame;
  };
  return core::SensorStream(std::move(info), std::move(timestamps), std::move(poses),
                            std::move(loader));
}

core::Dataset makeRealDataset(const std::string& name, const std::string& root,
                              core::SensorStream sensor) {
  core::Dataset d;
  d.name = name;
  d.root = root;
  d.labels = core::LabelSet::geometry();
  d.sensors.push_back(std::move(sensor));
  return d;
}

core::RigidTransform readPoseFile(const std::string& path) {
  return core::RigidTransform::fromMatrix(readMatrix(path, 4, 4), path);
}

core::PinholeIntrinsics intrinsicsFromK(const Eigen::Matrix3d& K, int width, int height,
                                        const std::string& path) {
  if (!K.allFinite()) throw core::IoError(path, "camera matrix contains NaN or infinite entries");
  // Tolerances absorb the rounding of text files; anything larger is a different camera model.
  const double tol = 1e-6 * std::max(1.0, std::abs(K(0, 0)));
  if (std::abs(K(1, 0)) > tol || std::abs(K(2, 0)) > 1e-9 || std::abs(K(2, 1)) > 1e-9 ||
      std::abs(K(2, 2) - 1) > 1e-9) {
    std::ostringstream s;
    s << "not a pinhole camera matrix [fx 0 cx; 0 fy cy; 0 0 1]: got rows [" << K.row(0) << "; "
      << K.row(1) << "; " << K.row(2) << "]";
    throw core::IoError(path, s.str());
  }
  if (std::abs(K(0, 1)) > tol)
    throw core::IoError(path, "camera matrix has skew " + std::to_string(K(0, 1)) +
                                  " (only zero-skew pinhole cameras are supported)");
  core::PinholeIntrinsics k;
  k.fx = K(0, 0);
  k.fy = K(1, 1);
  k.cx = K(0, 2);
  k.cy = K(1, 2);
  k.width = width;
  k.height = height;
  k.validate(path);
  return k;
}

}  // namespace semfuse::io::internal
