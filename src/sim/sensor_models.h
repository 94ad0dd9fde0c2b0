#pragma once
/// @file Simulated depth sensors (docs/method.md §8). Each turns what the renderer sees into the
/// frame a real sensor of that kind would deliver, with its characteristic failure modes.

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/sensor.h"
#include "sim/renderer.h"

namespace semfuse::sim {

/// Per-sensor configuration; `model` picks the simulation.
struct SensorSpec {
  std::string name;   ///< unique in a dataset
  std::string model;  ///< perfect, kinect, noisy-kinect, stereo-bm, stereo-sgbm, stereo-net, mono, tof
  core::PinholeIntrinsics intrinsics;
  double frame_rate_hz = 30;
  double stereo_baseline_m = 0;  ///< stereo models
  int frame_step = 1;            ///< uses every n-th pose of the trajectory
};

/// Defaults for each model at the given resolution (kinect-like optics: f = 585 px at 640×480,
/// scaled; stereo baseline 0.12 m; frame rates 30 / 15 / 10 Hz), named after the model.
SensorSpec defaultSensorSpec(const std::string& model, int width = 320, int height = 240);
/// The models simulate() knows, for --help texts and validation.
const std::vector<std::string>& sensorModels();

/// Nguyen, Izadi & Lovell (2012) Kinect axial noise σ_z(z, θ) in metres, θ the incidence angle:
/// 0.0012 + 0.0019 (z − 0.4)² + 0.0001/√z · θ²/(π/2 − θ)². θ is clamped to [0, 1.5] rad (the
/// sensor returns nothing beyond ~1.4 rad; the clamp keeps the value finite), z to ≥ 1 mm.
double kinectAxialSigma(double z_m, double theta_rad);
/// The depth noise σ_z(z) in metres a hand-crafted weighting assumes for a sensor `model` at
/// normal incidence (pipeline/fusion_weights.h): kinect and noisy-kinect Nguyen's σ_z(z, 0)
/// (noisy-kinect's outliers are not a Gaussian σ and are left out, as a hand-crafted model
/// would); stereo-bm / stereo-sgbm z²·σ_d / (f·b) with a matching accuracy σ_d = 0.5 px,
/// stereo-net with its textured-surface σ_d = 0.25 px;
/// mono 5 % of z (its per-frame scale error); tof 1 cm + 0.5 %·z; perfect 1 mm. Throws
/// std::invalid_argument for another model (a real sensor), naming it.
double depthSigma(const std::string& model, double z_m, double focal_px, double baseline_m);
/// Lateral noise σ_L(θ) in pixels of the native 640×480 depth image: 0.8 + 0.035 θ/(π/2 − θ),
/// θ clamped as above.
double kinectLateralSigmaPx(double theta_rad);

/// Simulates one frame of `spec`'s sensor at camera pose T_world_camera. The models:
/// - perfect: rendered depth, exact labels, noise-free intensity;
/// - kinect: Nguyen et al. (2012) axial noise (total, 1/8-px disparity quantisation included)
///   and lateral noise, dropouts at depth edges, in the projector's shadow, at grazing angles,
///   on dark and specular materials, outside 0.5–4.5 m;
/// - noisy-kinect: kinect plus 1 % outliers N(0, (2 m)²) (reflected to stay positive);
/// - stereo-bm / stereo-sgbm: OpenCV StereoBM / StereoSGBM on the rendered, noisy 8-bit pair;
/// - stereo-net: learned-stereo-like (PSMNet-like) dense disparity with smooth, texture-dependent
///   errors and edges smoothed across (the pair is rendered for the `n` feature);
/// - mono: blurred depth with a per-frame scale error N(1, 0.05²) and a smooth bias;
/// - tof: range noise 1 cm + 0.5 %·z and flying pixels at depth edges.
/// The noise models themselves live in sim/internal/sensor_noise.h. Fills depth (metres,
/// 0 = invalid), intensity (8-bit), 2D semantic labels with realistic errors, and for stereo
/// models the right image; T_world_camera is copied into the frame, the timestamp is left to
/// the caller. `rng` drives every random choice (deterministic for its seed).
/// `outlier_mask` (optional) receives 1 where an outlier was injected (noisy-kinect) — the
/// simulator's ground truth for tests of learned confidences — and 0 elsewhere.
/// `scene` (optional) is the scene `renderer` was built from: its materials drive the
/// structured-light dropouts on dark and specular surfaces and its class count bounds the
/// segmentation's confusion. Without it no material dropouts are simulated and confusion
/// draws from the classes up to the largest one in view.
/// Throws std::invalid_argument for an unknown model (listing the known ones) or invalid
/// intrinsics.
core::Frame simulateFrame(const SensorSpec& spec, const Renderer& renderer,
                          const core::RigidTransform& T_world_camera, std::mt19937_64& rng,
                          core::Image<uint8_t>* outlier_mask = nullptr,
                          const Scene* scene = nullptr);

/// 2D semantic segmentation with realistic errors: ground-truth labels with eroded/dilated
/// class boundaries (a few pixels change to the neighbouring class or to kNoLabel) and
/// occasional blobs confused with another class. `num_classes` bounds the confusion.
core::LabelImage corruptSegmentation(const core::LabelImage& truth, int num_classes,
                                     std::mt19937_64& rng);

}  // namespace semfuse::sim
