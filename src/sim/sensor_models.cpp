#include "sim/sensor_models.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/internal/sensor_noise.h"

namespace semfuse::sim {
namespace {

/// Photometric noise of the 8-bit images (gray levels): a little sensor noise, enough that
/// stereo on a textureless wall matches noise rather than structure.
constexpr double kImageNoiseGray = 2.0;

std::string knownModels() {
  std::string list;
  for (const std::string& m : sensorModels()) list += (list.empty() ? "" : ", ") + m;
  return list;
}

void requireKnownModel(const std::string& model, const char* what) {
  const auto& models = sensorModels();
  if (std::find(models.begin(), models.end(), model) == models.end()) {
    throw std::invalid_argument(std::string(what) + ": unknown sensor model '" + model +
                                "' (known: " + knownModels() + ")");
  }
}

bool isStereo(const std::string& model) {
  return model == "stereo-bm" || model == "stereo-sgbm" || model == "stereo-net";
}

/// Classes available for confusion: the scene's, or those up to the largest label in view.
int classCount(const core::LabelImage& labels, const Scene* scene) {
  if (scene && !scene->classes.empty()) return static_cast<int>(scene->classes.size());
  int largest = -1;
  for (uint16_t l : labels.storage()) {
    if (l != core::kNoLabel) largest = std::max(largest, static_cast<int>(l));
  }
  return largest + 1;
}

}  // namespace

const std::vector<std::string>& sensorModels() {
  static const std::vector<std::string> models = {
      "perfect", "kinect", "noisy-kinect", "stereo-bm", "stereo-sgbm", "stereo-net", "mono", "tof"};
  return models;
}

SensorSpec defaultSensorSpec(const std::string& model, int width, int height) {
  requireKnownModel(model, "defaultSensorSpec");
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("defaultSensorSpec: image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " must be positive");
  }
  SensorSpec spec;
  spec.name = model;
  spec.model = model;
  // Kinect-like optics: f = 585 px at 640×480 (Nguyen et al. 2012), scaled with the width.
  spec.intrinsics.width = width;
  spec.intrinsics.height = height;
  spec.intrinsics.fx = spec.intrinsics.fy = 585.0 * width / 640.0;
  spec.intrinsics.cx = (width - 1) / 2.0;
  spec.intrinsics.cy = (height - 1) / 2.0;
  if (isStereo(model)) {
    spec.stereo_baseline_m = 0.12;
    spec.frame_rate_hz = 15;
  } else if (model == "mono") {
    spec.frame_rate_hz = 10;
  } else {
    spec.frame_rate_hz = 30;  // perfect, kinect, noisy-kinect, tof
  }
  spec.frame_step = 1;
  return spec;
}

double kinectAxialSigma(double z_m, double theta_rad) {
  const double z = std::max(z_m, 1e-3);
  const double theta = std::clamp(theta_rad, 0.0, 1.5);
  const double grazing = theta / (M_PI / 2 - theta);
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) + 0.0001 / std::sqrt(z) * grazing * grazing;
}

double kinectLateralSigmaPx(double theta_rad) {
  const double theta = std::clamp(theta_rad, 0.0, 1.5);
  return 0.8 + 0.035 * theta / (M_PI / 2 - theta);
}

core::Frame simulateFrame(const SensorSpec& spec, const Renderer& renderer,
                          const core::RigidTransform& T_world_camera, std::mt19937_64& rng,
                          core::Image<uint8_t>* outlier_mask, const Scene* scene) {
  requireKnownModel(spec.model, "simulateFrame");
  const core::PinholeIntrinsics& K = spec.intrinsics;
  K.validate("simulateFrame: sensor '" + spec.name + "'");
  const std::vector<Material>* materials = scene ? &scene->materials : nullptr;

  core::Frame frame;
  frame.T_world_camera = T_world_camera;
  if (outlier_mask) *outlier_mask = core::Image<uint8_t>(K.width, K.height, 1, 0);

  if (isStereo(spec.model)) {
    if (!(spec.stereo_baseline_m > 0)) {
      throw std::invalid_argument("simulateFrame: stereo sensor '" + spec.name +
                                  "' needs stereo_baseline_m > 0");
    }
    const auto [left, right] = renderer.renderStereo(K, T_world_camera, spec.stereo_baseline_m);
    frame.intensity = internal::toGray(left.intensity, kImageNoiseGray, rng);
    frame.right_intensity = internal::toGray(right.intensity, kImageNoiseGray, rng);
    if (spec.model == "stereo-net") {
      frame.depth_m = internal::simulateStereoNetDepth(left.depth_m, frame.intensity, K.fx, spec.stereo_baseline_m, rng);
    } else {
      frame.depth_m =
          internal::stereoDepth(frame.intensity, frame.right_intensity, K.fx, spec.stereo_baseline_m,
                                spec.model == "stereo-bm" ? internal::StereoAlgorithm::kBM
                                                          : internal::StereoAlgorithm::kSGBM);
    }
    if (!left.labels.empty()) {
      frame.labels = corruptSegmentation(left.labels, classCount(left.labels, scene), rng);
    }
    return frame;
  }

  RenderRequest request;
  // Only the structured-light model looks at surface orientation and material.
  request.normals = false;
  request.material = spec.model == "kinect" || spec.model == "noisy-kinect";
  request.incidence = request.material;
  const RenderedView view = renderer.render(K, T_world_camera, request);

  if (spec.model == "perfect") {
    // Exact depth, exact labels, noise-free intensity: the reference sensor.
    frame.depth_m = view.depth_m;
    frame.labels = view.labels;
    if (!view.intensity.empty()) frame.intensity = internal::toGray(view.intensity, 0, rng);
    return frame;
  }
  if (spec.model == "kinect" || spec.model == "noisy-kinect") {
    frame.depth_m = internal::simulateKinectDepth(view, K, materials, rng);
    if (spec.model == "noisy-kinect") internal::injectOutliers(&frame.depth_m, rng, outlier_mask);
  } else if (spec.model == "mono") {
    frame.depth_m = internal::simulateMonoDepth(view.depth_m, rng);
  } else {  // tof
    frame.depth_m = internal::simulateTofDepth(view.depth_m, rng);
  }
  if (!view.intensity.empty()) {
    frame.intensity = internal::toGray(view.intensity, kImageNoiseGray, rng);
  }
  if (!view.labels.empty()) {
    frame.labels = corruptSegmentation(view.labels, classCount(view.labels, scene), rng);
  }
  return frame;
}

core::LabelImage corruptSegmentation(const core::LabelImage& truth, int num_classes,
                                     std::mt19937_64& rng) {
  return internal::corruptSegmentation(truth, num_classes, rng, internal::SegmentationNoise{});
}

double depthSigma(const std::string& model, double z_m, double focal_px, double baseline_m) {
  const double z = std::max(z_m, 1e-3);
  if (model == "kinect" || model == "noisy-kinect") return kinectAxialSigma(z, 0.0);
  if (model == "stereo-bm" || model == "stereo-sgbm") {
    if (!(focal_px > 0) || !(baseline_m > 0))
      throw std::invalid_argument("depthSigma: stereo model '" + model + "' needs a focal length and a baseline");
    constexpr double kMatchingSigmaPx = 0.5;
    return z * z * kMatchingSigmaPx / (focal_px * baseline_m);
  }
  if (model == "stereo-net") {
    if (!(focal_px > 0) || !(baseline_m > 0))
      throw std::invalid_argument("depthSigma: stereo model '" + model + "' needs a focal length and a baseline");
    constexpr double kTexturedSigmaPx = 0.25;  // internal::StereoNetParams on textured surfaces
    return z * z * kTexturedSigmaPx / (focal_px * baseline_m);
  }
  if (model == "mono") return 0.05 * z;
  if (model == "tof") return 0.01 + 0.005 * z;
  if (model == "perfect") return 1e-3;
  throw std::invalid_argument("no depth noise model for sensor model '" + model +
                              "' (known: kinect, noisy-kinect, stereo-bm, stereo-sgbm, stereo-net, mono, tof, perfect)");
}

}  // namespace semfuse::sim
