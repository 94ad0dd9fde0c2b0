#include "sim/internal/sensor_noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "sim/sensor_models.h"

namespace semfuse::sim::internal {
namespace {

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/// Lookup of preQuantisationSigma: phase ∈ [0, 0.5] (the std is symmetric under p → 1 − p),
/// target ∈ [0, kMaxTarget] steps.
class SigmaTable {
 public:
  static constexpr int kPhases = 33;   // phase step 1/64
  static constexpr int kTargets = 97;  // target step 1/32
  static constexpr double kMaxTarget = 3.0;

  SigmaTable() {
    for (int i = 0; i < kPhases; ++i) {
      const double phase = 0.5 * i / (kPhases - 1);
      for (int j = 0; j < kTargets; ++j) {
        table_[i][j] = solve(kMaxTarget * j / (kTargets - 1), phase);
      }
    }
  }

  double lookup(double target, double phase) const {
    const double x = phase * 2 * (kPhases - 1);
    const double y = target / kMaxTarget * (kTargets - 1);
    const int i = std::min(static_cast<int>(x), kPhases - 2);
    const int j = std::min(static_cast<int>(y), kTargets - 2);
    const double fx = x - i, fy = y - j;
    return (1 - fx) * ((1 - fy) * table_[i][j] + fy * table_[i][j + 1]) +
           fx * ((1 - fy) * table_[i + 1][j] + fy * table_[i + 1][j + 1]);
  }

 private:
  // The rounded Gaussian's std rises monotonically with σ once σ is past the first few
  // hundredths of a step, and the targets the Kinect curve asks for (≥ 0.5 step over
  // 0.5–4.5 m) lie far beyond that, so bisection finds the one relevant root.
  static double solve(double target, double phase) {
    if (roundedGaussianStd(0, phase) >= target) return 0;
    double lo = 0, hi = target + 1;
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (lo + hi);
      (roundedGaussianStd(mid, phase) < target ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  std::array<std::array<double, kTargets>, kPhases> table_{};
};

const SigmaTable& sigmaTable() {
  static const SigmaTable table;  // thread-safe one-time construction (~10 ms)
  return table;
}

/// Incidence angle per pixel: the view's, else from its normals and the pixel's ray, else 0.
std::vector<float> incidenceAngles(const RenderedView& view, const core::PinholeIntrinsics& K) {
  const int w = view.depth_m.width(), h = view.depth_m.height();
  std::vector<float> theta(static_cast<size_t>(w) * h, 0.f);
  if (!view.incidence_rad.empty()) {
    std::copy(view.incidence_rad.storage().begin(), view.incidence_rad.storage().end(),
              theta.begin());
  } else if (!view.normals.empty()) {
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const double rx = (u - K.cx) / K.fx, ry = (v - K.cy) / K.fy;
        const double n = std::sqrt(rx * rx + ry * ry + 1);
        const double c = std::abs(rx * view.normals(u, v, 0) + ry * view.normals(u, v, 1) +
                                  view.normals(u, v, 2)) /
                         n;
        theta[static_cast<size_t>(v) * w + u] = static_cast<float>(std::acos(std::min(c, 1.0)));
      }
    }
  }
  return theta;
}

void checkView(const RenderedView& view, const core::PinholeIntrinsics& K, const char* what) {
  if (view.depth_m.empty() || view.depth_m.width() != K.width ||
      view.depth_m.height() != K.height) {
    throw std::invalid_argument(
        std::string(what) + ": depth image " + std::to_string(view.depth_m.width()) + "x" +
        std::to_string(view.depth_m.height()) + " does not match the intrinsics " +
        std::to_string(K.width) + "x" + std::to_string(K.height));
  }
}

/// Largest |Δz| to the 3×3 neighbours of (u, v) (a missing neighbour counts as a jump of z),
/// and the neighbour's depth.
float maxNeighbourJump(const core::DepthImage& depth, int u, int v, float* other) {
  const float z = depth(u, v);
  float best = 0;
  *other = z;
  for (int dv = -1; dv <= 1; ++dv) {
    const int vv = v + dv;
    if (vv < 0 || vv >= depth.height()) continue;
    for (int du = -1; du <= 1; ++du) {
      const int uu = u + du;
      if (uu < 0 || uu >= depth.width()) continue;
      const float jump = std::abs(depth(uu, vv) - z);
      if (jump > best) {
        best = jump;
        *other = depth(uu, vv);
      }
    }
  }
  return best;
}

}  // namespace

double roundedGaussianStd(double sigma_steps, double phase) {
  if (sigma_steps < 1e-12) return 0;  // deterministic rounding
  const int k0 = static_cast<int>(std::floor(phase - 8 * sigma_steps - 1));
  const int k1 = static_cast<int>(std::ceil(phase + 8 * sigma_steps + 1));
  double sum = 0, sum2 = 0, mass = 0;
  for (int k = k0; k <= k1; ++k) {
    const double p =
        normalCdf((k + 0.5 - phase) / sigma_steps) - normalCdf((k - 0.5 - phase) / sigma_steps);
    sum += p * k;
    sum2 += p * k * k;
    mass += p;
  }
  const double mean = sum / mass;
  return std::sqrt(std::max(0.0, sum2 / mass - mean * mean));
}

double preQuantisationSigma(double target_steps, double phase) {
  phase -= std::floor(phase);
  if (phase > 0.5) phase = 1 - phase;
  if (target_steps >= SigmaTable::kMaxTarget) {
    // Sheppard's correction: for σ ≳ 1 step the rounding error is uniform and independent of
    // the signal, so variances add.
    return std::sqrt(target_steps * target_steps - 1.0 / 12.0);
  }
  return sigmaTable().lookup(std::max(0.0, target_steps), phase);
}

core::DepthImage simulateKinectDepth(const RenderedView& view, const core::PinholeIntrinsics& K,
                                     const std::vector<Material>* materials, std::mt19937_64& rng,
                                     const KinectParams& params) {
  checkView(view, K, "simulateKinectDepth");
  const core::DepthImage& depth = view.depth_m;
  const int w = depth.width(), h = depth.height();
  const size_t n = static_cast<size_t>(w) * h;
  Random random(rng);
  const std::vector<float> theta = incidenceAngles(view, K);
  const bool has_material = materials && !view.material.empty() && view.material.width() == w &&
                            view.material.height() == h;

  // Projector shadow (Nguyen et al. 2012 §3: no depth where the IR pattern cannot reach). The
  // projector sits b to the camera's right (+x), so it sees camera pixel u at projector column
  // u − f·b/z; pixel u is shadowed when a pixel to its right maps to a projector column at or
  // left of it (something nearer blocks that projector ray). One right-to-left scan per row.
  const double f_image = K.fx;
  std::vector<uint8_t> drop_shadow(n, 0);
  for (int v = 0; v < h; ++v) {
    double min_column = std::numeric_limits<double>::infinity();
    for (int u = w - 1; u >= 0; --u) {
      const float z = depth(u, v);
      if (z <= 0) continue;
      const double column = u - f_image * params.baseline_m / z;
      if (min_column < column - 0.25) drop_shadow[static_cast<size_t>(v) * w + u] = 1;
      min_column = std::min(min_column, column);
    }
    // The one-pixel band on the shadowed side: the pattern there is too sparse to decode.
    for (int u = 1; u < w; ++u) {
      uint8_t& here = drop_shadow[static_cast<size_t>(v) * w + u - 1];
      if (drop_shadow[static_cast<size_t>(v) * w + u] == 1 && here == 0) here = 2;
    }
  }

  // Per source pixel: whether the sensor reports a depth there (one uniform per pixel; the
  // independent failure causes combine as 1 − Π(1 − p_i)).
  std::vector<uint8_t> usable(n, 0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const float z = depth(u, v);
      const double draw = random.uniform();
      if (z <= 0 || z < params.min_range_m || z > params.max_range_m) continue;
      double keep = 1 - params.speckle_drop_p;
      float other;
      if (maxNeighbourJump(depth, u, v, &other) > params.edge_jump_rel * z) {
        keep *= 1 - params.edge_drop_p;
      }
      if (drop_shadow[i]) keep *= 1 - params.shadow_drop_p;
      if (theta[i] > params.grazing_rad) keep *= 1 - params.grazing_drop_p;
      if (has_material) {
        const uint16_t id = view.material(u, v);
        if (id < materials->size()) {
          const Material& m = (*materials)[id];
          if (m.albedo < params.dark_albedo) keep *= 1 - params.dark_drop_p;
          if (m.specular) keep *= 1 - params.specular_drop_p;
        }
      }
      usable[i] = draw < keep;
    }
  }

  // Axial noise in the disparity domain of the native 640-wide sensor (the Kinect decodes the
  // pattern at that resolution; lower resolutions are downsampled Kinects).
  const double f_native = K.fx * params.native_width_px / w;
  const double fb = f_native * params.baseline_m;
  const double step = params.disparity_step_px;
  const double lateral_scale = static_cast<double>(w) / params.native_width_px;
  core::DepthImage out(w, h, 1, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      int su = u, sv = v;
      if (params.lateral_noise) {
        // Lateral noise: the depth at (u, v) is the one decoded around a displaced window.
        const double sigma_l =
            kinectLateralSigmaPx(theta[static_cast<size_t>(v) * w + u]) * lateral_scale;
        su = std::clamp(u + static_cast<int>(std::lround(sigma_l * random.normal())), 0, w - 1);
        sv = std::clamp(v + static_cast<int>(std::lround(sigma_l * random.normal())), 0, h - 1);
      }
      const size_t s = static_cast<size_t>(sv) * w + su;
      const double noise = random.normal();
      if (!usable[s]) continue;
      const double z = depth(su, sv);
      // Total std target in disparity steps: σ_d = σ_z · f·b / z² (first order in z).
      const double target = kinectAxialSigma(z, theta[s]) * fb / (z * z) / step;
      const double x = fb / z / step;  // true disparity in steps
      const double sigma = preQuantisationSigma(target, x - std::floor(x));
      const double q = std::nearbyint(x + sigma * noise);
      if (q <= 0) continue;
      out(u, v) = static_cast<float>(fb / (q * step));
    }
  }
  return out;
}

int injectOutliers(core::DepthImage* depth, std::mt19937_64& rng, core::Image<uint8_t>* mask,
                   double probability, double sigma_m) {
  Random random(rng);
  if (mask) *mask = core::Image<uint8_t>(depth->width(), depth->height(), 1, 0);
  int count = 0;
  float* d = depth->data();
  for (size_t i = 0; i < depth->size(); ++i) {
    if (d[i] <= 0) continue;
    if (!random.bernoulli(probability)) continue;
    double value = d[i] + sigma_m * random.normal();
    // Reflect rather than invalidate: an invalid pixel would no longer be an outlier, and the
    // fraction would fall below `probability` (by ~P(N(z, σ²) ≤ 0) ≈ 30 % at z = 1 m).
    value = std::max(std::abs(value), 1e-3);
    d[i] = static_cast<float>(value);
    if (mask) mask->data()[i] = 1;
    ++count;
  }
  return count;
}

core::GrayImage toGray(const core::Image<float>& intensity, double noise_sigma_gray,
                       std::mt19937_64& rng) {
  Random random(rng);
  core::GrayImage out(intensity.width(), intensity.height(), 1, 0);
  const float* in = intensity.data();
  for (size_t i = 0; i < out.size(); ++i) {
    double g = 255.0 * in[i * intensity.channels()];
    if (noise_sigma_gray > 0) g += noise_sigma_gray * random.normal();
    out.data()[i] = static_cast<uint8_t>(std::clamp(std::nearbyint(g), 0.0, 255.0));
  }
  return out;
}

core::DepthImage simulateStereoNetDepth(const core::DepthImage& depth, const core::GrayImage& left,
                                        double fx, double baseline_m, std::mt19937_64& rng,
                                        const StereoNetParams& params) {
  if (depth.width() != left.width() || depth.height() != left.height())
    throw std::invalid_argument("simulateStereoNetDepth: depth and image sizes differ");
  Random random(rng);
  const int w = depth.width(), h = depth.height();
  const double fb = fx * baseline_m;
  // Disparity, blurred by normalised convolution over the hit pixels: across a depth edge the
  // foreground's and background's disparities mix.
  cv::Mat disparity(h, w, CV_32F, cv::Scalar(0)), valid(h, w, CV_32F, cv::Scalar(0));
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      if (depth(u, v) > 0) {
        disparity.at<float>(v, u) = float(fb / depth(u, v));
        valid.at<float>(v, u) = 1;
      }
  const double edge_sigma = std::max(0.7, params.edge_blur_px_at_640 * w / 640.0);
  cv::Mat num, den;
  cv::GaussianBlur(disparity, num, cv::Size(0, 0), edge_sigma, edge_sigma, cv::BORDER_REFLECT);
  cv::GaussianBlur(valid, den, cv::Size(0, 0), edge_sigma, edge_sigma, cv::BORDER_REFLECT);
  // Local texture: the std of the left image over a 7×7 window.
  cv::Mat gray(h, w, CV_8U, const_cast<uint8_t*>(left.data())), g, g2, mean, mean2;
  gray.convertTo(g, CV_32F);
  g2 = g.mul(g);
  cv::blur(g, mean, cv::Size(7, 7), cv::Point(-1, -1), cv::BORDER_REFLECT);
  cv::blur(g2, mean2, cv::Size(7, 7), cv::Point(-1, -1), cv::BORDER_REFLECT);
  // A smooth unit-variance error field: white noise low-passed and renormalised.
  const double corr = std::max(1.0, params.error_correlation_px_at_640 * w / 640.0);
  cv::Mat field(h, w, CV_32F);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) field.at<float>(v, u) = float(random.normal());
  cv::GaussianBlur(field, field, cv::Size(0, 0), corr, corr, cv::BORDER_REFLECT);
  // The std of Gaussian-filtered white noise: 1 / (2 √π σ) in 2D.
  field *= float(2 * std::sqrt(M_PI) * corr);
  core::DepthImage out(w, h, 1, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (depth(u, v) <= 0) continue;  // nothing hit: no disparity to regress
      const double texture = std::sqrt(std::max(0.f, mean2.at<float>(v, u) - mean.at<float>(v, u) * mean.at<float>(v, u)));
      const double t = std::min(1.0, texture / params.texture_gray);
      const double sigma = params.sigma_textureless_px + t * (params.sigma_textured_px - params.sigma_textureless_px);
      const double d = num.at<float>(v, u) / den.at<float>(v, u) + sigma * field.at<float>(v, u);
      if (d >= 1) out(u, v) = float(fb / d);
    }
  }
  return out;
}

core::DepthImage simulateMonoDepth(const core::DepthImage& depth, std::mt19937_64& rng,
                                   const MonoParams& params, double* scale_out) {
  Random random(rng);
  const int w = depth.width(), h = depth.height();
  // Normalised convolution, so that pixels beside holes are not pulled towards 0.
  cv::Mat z(h, w, CV_32F, const_cast<float*>(depth.data()));
  cv::Mat valid = z > 0;
  cv::Mat valid_f;
  valid.convertTo(valid_f, CV_32F, 1.0 / 255);
  const double sigma = std::max(4.0, params.blur_sigma_px_at_640 * w / 640.0);
  cv::Mat num, den;
  cv::GaussianBlur(z, num, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  cv::GaussianBlur(valid_f, den, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);

  double mean = 0;
  int count = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (depth(u, v) > 0) {
        mean += num.at<float>(v, u) / den.at<float>(v, u);
        ++count;
      }
    }
  }
  mean = count ? mean / count : 0;
  const double scale = 1 + params.scale_sigma * random.normal();
  if (scale_out) *scale_out = scale;
  // A smooth relative error field: three random plane waves of 0.3–1.5 cycles per image.
  struct Wave {
    double a, ku, kv, phase;
  };
  std::array<Wave, 3> waves;
  for (Wave& wave : waves) {
    wave.a = params.field_amplitude / std::sqrt(3.0) * random.normal();
    const double cycles = 0.3 + 1.2 * random.uniform();
    const double angle = 2 * M_PI * random.uniform();
    wave.ku = 2 * M_PI * cycles * std::cos(angle) / w;
    wave.kv = 2 * M_PI * cycles * std::sin(angle) / h;
    wave.phase = 2 * M_PI * random.uniform();
  }
  core::DepthImage out(w, h, 1, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      if (depth(u, v) <= 0) continue;  // holes only where nothing was hit
      const double zb = num.at<float>(v, u) / den.at<float>(v, u);
      double field = 1;
      for (const Wave& wave : waves)
        field += wave.a * std::cos(wave.ku * u + wave.kv * v + wave.phase);
      const double value = scale * (zb + params.regression_to_mean * (mean - zb)) * field;
      out(u, v) = static_cast<float>(std::max(value, 1e-3));
    }
  }
  return out;
}

core::DepthImage simulateTofDepth(const core::DepthImage& depth, std::mt19937_64& rng) {
  Random random(rng);
  const int w = depth.width(), h = depth.height();
  core::DepthImage out(w, h, 1, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = depth(u, v);
      const double noise = random.normal();
      const double mix = random.uniform();
      if (z <= 0) continue;
      float other;
      double value = z;
      if (maxNeighbourJump(depth, u, v, &other) > 0.04 * z && other > 0) {
        value = mix * z + (1 - mix) * other;  // flying pixel: both returns integrated
      }
      value += (0.01 + 0.005 * value) * noise;
      if (value < 0.2 || value > 6.0) continue;
      out(u, v) = static_cast<float>(value);
    }
  }
  return out;
}

}  // namespace semfuse::sim::internal
