#pragma once
/// @file The per-model noise of the simulated sensors (docs/method.md §8), on already-rendered
/// views, so that each model can be tested without the renderer. sensor_models.cpp renders
/// and then calls these.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/image.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace semfuse::sim::internal {

/// Small, portable random helpers on the caller's engine (std::normal_distribution differs
/// between standard libraries; these give the same numbers everywhere for a seed).
class Random {
 public:
  explicit Random(std::mt19937_64& engine) : engine_(engine) {}
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Standard normal (Box–Muller, both values used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }
  /// Uniform integer in [lo, hi].
  int uniformInt(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }
  bool bernoulli(double p) { return uniform() < p; }

 private:
  std::mt19937_64& engine_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// ---- Kinect (structured light), Nguyen, Izadi & Lovell 2012 -------------------------------

/// Standard deviation, in quantisation steps, of round(p + σ·N(0, 1)): a Gaussian of std σ
/// (in steps) around a true value whose position between two quantisation levels is the phase
/// p ∈ [0, 1). Exact (sum over the levels).
double roundedGaussianStd(double sigma_steps, double phase);

/// The pre-quantisation std (in steps) for which roundedGaussianStd(·, phase) equals
/// `target_steps`: from a lookup table solved by bisection once (phase step 1/64, target step
/// 1/32 up to 3 steps; beyond, Sheppard's correction √(t² − 1/12), exact there to < 1e-6).
/// 0 when the target is below what rounding alone gives at that phase.
double preQuantisationSigma(double target_steps, double phase);

struct KinectParams {
  double baseline_m = 0.075;  ///< projector–IR camera baseline of the Kinect v1
  int native_width_px = 640;  ///< disparity is computed at this resolution (f ≈ 585 px)
  double disparity_step_px = 1.0 / 8.0;  ///< sub-pixel disparity quantisation of the Kinect
  double min_range_m = 0.5, max_range_m = 4.5;
  double grazing_rad = 1.4;  ///< dropout above this incidence angle
  double grazing_drop_p = 0.95;
  double edge_jump_rel = 0.04;  ///< depth edge: |Δz| > this · z within the 3×3 neighbourhood
  double edge_drop_p = 0.9;
  double shadow_drop_p = 0.97;  ///< projector shadow and the one-pixel band beside it
  float dark_albedo = 0.1f;     ///< albedo below this is "dark": too little IR comes back
  double dark_drop_p = 0.9;
  double specular_drop_p = 0.9;   ///< the speckle pattern is reflected away
  double speckle_drop_p = 0.003;  ///< isolated random dropouts
  bool lateral_noise = true;
};

/// Kinect depth from a rendered view (needs depth_m; uses incidence_rad — or normals when it
/// is empty — and material when present). Axial noise in the disparity domain d = f·b/z at the
/// native resolution, calibrated per pixel so that noise plus 1/8-pixel quantisation has
/// exactly Nguyen's σ_z(z, θ) in depth (a curve measured on quantised output, so the
/// quantisation is part of it, not added to it); lateral noise by sampling the depth of a
/// pixel offset by N(0, σ_L) (σ_L scaled from 640 px to the image width); dropouts at depth
/// edges, in the projector's shadow, at grazing angles, on dark and specular materials, out of
/// range, and random speckle. `materials` may be null (no material dropouts).
core::DepthImage simulateKinectDepth(const RenderedView& view, const core::PinholeIntrinsics& K,
                                     const std::vector<Material>* materials, std::mt19937_64& rng,
                                     const KinectParams& params = {});

/// The paper's ScanNet protocol: each valid pixel independently, with `probability`, gets
/// additive N(0, σ²) (σ = sigma_m). A result ≤ 0 is reflected (|value|, at least 1 mm), so
/// the pixel stays a valid outlier and the outlier fraction is exactly `probability` in
/// expectation. `mask` (optional) is resized to the depth image and receives 1 at the
/// outliers, 0 elsewhere. Returns the number of outliers.
int injectOutliers(core::DepthImage* depth, std::mt19937_64& rng, core::Image<uint8_t>* mask,
                   double probability = 0.01, double sigma_m = 2.0);

// ---- images -----------------------------------------------------------------------------

/// 8-bit image of a [0, 1] intensity with additive Gaussian noise of `noise_sigma_gray` gray
/// levels (0: exact rounding).
core::GrayImage toGray(const core::Image<float>& intensity, double noise_sigma_gray,
                       std::mt19937_64& rng);

// ---- stereo -----------------------------------------------------------------------------

enum class StereoAlgorithm { kBM, kSGBM };

/// Disparity search range (a multiple of 16) covering depths down to `min_depth_m`.
int stereoNumDisparities(double fx, double baseline_m, double min_depth_m = 0.5);

/// Depth of a rectified 8-bit pair by OpenCV's StereoBM or StereoSGBM: depth = fx·b/d, 0 where
/// the algorithm returns no disparity (d ≤ 0; textureless regions, occlusions, the left band
/// of numDisparities columns that no right pixel can match). Throws std::invalid_argument if
/// the images differ in size or are empty.
core::DepthImage stereoDepth(const core::GrayImage& left, const core::GrayImage& right, double fx,
                             double baseline_m, StereoAlgorithm algorithm);

struct StereoNetParams {
  double sigma_textured_px = 0.25;    ///< disparity error on well-textured surfaces
  double sigma_textureless_px = 1.0;  ///< ... where the left image has no texture to match
  double texture_gray = 6;            ///< local intensity std (gray levels) counted as textured
  double error_correlation_px_at_640 = 10;  ///< errors are smooth, as a network regresses them
  double edge_blur_px_at_640 = 2.5;   ///< disparity is smoothed across depth edges
};

/// Learned-stereo-like depth (PSMNet-like, the paper's third stereo method): dense wherever the
/// surface was hit at a disparity ≥ 1 px, including textureless walls (a network fills them
/// from context); disparity f·b/z smoothed across depth edges (foreground and background
/// blend, "edge fattening") plus a spatially correlated error whose std grows from
/// sigma_textured_px to sigma_textureless_px as the left image's local texture vanishes.
core::DepthImage simulateStereoNetDepth(const core::DepthImage& depth, const core::GrayImage& left,
                                        double fx, double baseline_m, std::mt19937_64& rng,
                                        const StereoNetParams& params = {});

// ---- mono, ToF --------------------------------------------------------------------------

struct MonoParams {
  double blur_sigma_px_at_640 = 6;   ///< Gaussian low-pass, scaled to the width (≥ 4 px)
  double scale_sigma = 0.05;         ///< per-frame global scale ~ N(1, σ²)
  double regression_to_mean = 0.04;  ///< depth-dependent bias: z ← z + this·(z_mean − z)
  double field_amplitude = 0.02;     ///< smooth relative error field (a few low frequencies)
};

/// Monocular-network-like depth: normalised Gaussian blur of the hit pixels (edges blurred,
/// holes only where nothing was hit), per-frame scale, regression towards the frame's mean
/// depth, and a smooth low-frequency relative error. `scale_out` receives the frame's scale.
core::DepthImage simulateMonoDepth(const core::DepthImage& depth, std::mt19937_64& rng,
                                   const MonoParams& params = {}, double* scale_out = nullptr);

/// Time-of-flight depth: Gaussian range noise σ = 1 cm + 0.5 %·z and flying pixels at depth
/// edges (a random mix of the foreground and background depth, as a pixel integrating both
/// returns measures), range 0.2–6 m.
core::DepthImage simulateTofDepth(const core::DepthImage& depth, std::mt19937_64& rng);

// ---- segmentation -----------------------------------------------------------------------

struct SegmentationNoise {
  int max_boundary_shift_px = 3;   ///< boundaries move by 1..this pixels
  int cell_px = 24;                ///< boundary shift and direction vary per cell of this size
  double unlabelled_band_p = 0.3;  ///< fraction of cells whose boundary pixels become kNoLabel
  double blob_probability = 0.5;   ///< chance that a frame has confusion blobs at all
  int max_blobs = 3;
  double max_blob_fraction = 0.04;  ///< each blob's ellipse area, as a fraction of the image
};

/// Realistic 2D segmentation errors (see sim::corruptSegmentation): per cell, each pair of
/// adjacent classes has a winner whose region grows by 1..max_boundary_shift_px pixels into the
/// other's (dilation of one = erosion of the other), some boundary pixels become kNoLabel, and
/// occasional elliptic blobs of one class are confused with another random class (at most
/// max_blobs · max_blob_fraction of the image). kNoLabel pixels of the truth stay kNoLabel.
core::LabelImage corruptSegmentation(const core::LabelImage& truth, int num_classes,
                                     std::mt19937_64& rng, const SegmentationNoise& noise);

}  // namespace semfuse::sim::internal
