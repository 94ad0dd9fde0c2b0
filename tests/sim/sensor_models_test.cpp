// Tests of the simulated sensors (docs/method.md §8) on hand-built rendered views, so that each
// noise model is checked against its specification without the renderer.

#include "sim/sensor_models.h"

#include <gtest/gtest.h>

#include "common/hand_built_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

#include "common/synthetic.h"
#include "core/frame.h"
#include "sim/internal/sensor_noise.h"
#include "sim/renderer.h"

namespace semfuse::sim {
namespace {

core::PinholeIntrinsics camera(int w, int h) {
  core::PinholeIntrinsics K;
  K.width = w;
  K.height = h;
  K.fx = K.fy = 585.0 * w / 640.0;
  K.cx = (w - 1) / 2.0;
  K.cy = (h - 1) / 2.0;
  return K;
}

/// A fronto-parallel wall at depth z filling the image (normals facing the camera).
RenderedView wall(int w, int h, float z, uint16_t material = 0, float theta = 0) {
  RenderedView view;
  view.depth_m = core::DepthImage(w, h, 1, z);
  view.labels = core::LabelImage(w, h, 1, 2);
  view.normals = core::Image<float>(w, h, 3, 0.f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) view.normals(u, v, 2) = -1.f;
  }
  view.intensity = core::Image<float>(w, h, 1, 0.5f);
  view.material = core::Image<uint16_t>(w, h, 1, material);
  view.incidence_rad = core::Image<float>(w, h, 1, theta);
  return view;
}

struct Stats {
  double mean = 0, std = 0;
  double valid_fraction = 0;
};

Stats depthStats(const core::DepthImage& d) {
  double sum = 0, sum2 = 0;
  size_t n = 0;
  for (float z : d.storage()) {
    if (z <= 0) continue;
    sum += z;
    sum2 += double(z) * z;
    ++n;
  }
  Stats s;
  s.valid_fraction = double(n) / d.size();
  if (n) {
    s.mean = sum / n;
    s.std = std::sqrt(std::max(0.0, sum2 / n - s.mean * s.mean));
  }
  return s;
}

const std::vector<Material> kMaterials = [] {
  std::vector<Material> m(3);
  m[1].albedo = 0.05f;   // dark
  m[2].specular = true;  // glossy
  return m;
}();

// ---- Kinect ------------------------------------------------------------------------------

TEST(SensorModels, KinectAxialSigmaFormula) {
  EXPECT_NEAR(kinectAxialSigma(1.0, 0), 0.0012 + 0.0019 * 0.36, 1e-12);
  EXPECT_NEAR(kinectAxialSigma(3.0, 0), 0.0012 + 0.0019 * 6.76, 1e-12);
  const double t = 1.0;
  EXPECT_NEAR(kinectAxialSigma(2.0, t),
              0.0012 + 0.0019 * 2.56 + 0.0001 / std::sqrt(2.0) * t * t / std::pow(M_PI / 2 - t, 2),
              1e-12);
  EXPECT_NEAR(kinectLateralSigmaPx(0), 0.8, 1e-12);
  EXPECT_NEAR(kinectLateralSigmaPx(1.0), 0.8 + 0.035 / (M_PI / 2 - 1.0), 1e-12);
  EXPECT_TRUE(std::isfinite(kinectAxialSigma(1.0, M_PI / 2)));
}

// The noise models hand-crafted weightings assume (pipeline/fusion_weights.h).
TEST(SensorModels, DepthSigmaOfEachModel) {
  EXPECT_DOUBLE_EQ(depthSigma("kinect", 2.0, 292.5, 0), 0.0012 + 0.0019 * 2.56);
  EXPECT_DOUBLE_EQ(depthSigma("noisy-kinect", 2.0, 292.5, 0), depthSigma("kinect", 2.0, 292.5, 0));
  EXPECT_DOUBLE_EQ(depthSigma("stereo-sgbm", 2.0, 292.5, 0.12), 4.0 * 0.5 / (292.5 * 0.12));
  EXPECT_DOUBLE_EQ(depthSigma("stereo-bm", 1.0, 100, 0.1), 0.05);
  EXPECT_DOUBLE_EQ(depthSigma("stereo-net", 1.0, 100, 0.1), 0.025);
  EXPECT_DOUBLE_EQ(depthSigma("mono", 3.0, 292.5, 0), 0.15);
  EXPECT_DOUBLE_EQ(depthSigma("tof", 2.0, 292.5, 0), 0.02);
  EXPECT_DOUBLE_EQ(depthSigma("perfect", 5.0, 292.5, 0), 1e-3);
  EXPECT_THROW(depthSigma("stereo-sgbm", 2.0, 292.5, 0), std::invalid_argument);  // no baseline
  try {
    depthSigma("real", 1.0, 500, 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'real'"), std::string::npos) << e.what();
  }
}

// The calibration itself: the pre-quantisation σ from the table, rounded, has the target std at
// every phase, across the range of targets the Kinect curve asks for (≥ 0.5 step).
TEST(SensorModels, PreQuantisationSigmaGivesTargetStdAfterRounding) {
  double worst = 0;
  for (double target = 0.5; target <= 5.0; target += 0.0731) {
    for (double phase = 0; phase < 1; phase += 0.0437) {
      const double s = internal::preQuantisationSigma(target, phase);
      const double got = internal::roundedGaussianStd(s, phase);
      worst = std::max(worst, std::abs(got - target) / target);
    }
  }
  EXPECT_LT(worst, 0.01);
  // Naive Sheppard subtraction is not exact at phase 0 for the 3 m target (0.55 steps).
  const double t3 = 0.548;
  const double naive = internal::roundedGaussianStd(std::sqrt(t3 * t3 - 1.0 / 12), 0.0);
  const double calibrated = internal::roundedGaussianStd(internal::preQuantisationSigma(t3, 0), 0);
  std::printf("3 m target %.4f steps: naive %.4f, calibrated %.4f\n", t3, naive, calibrated);
  EXPECT_LT(std::abs(calibrated - t3), std::abs(naive - t3));
}

// Nguyen et al. 2012 measured σ_z on real (quantised) output: the simulated total std on a
// fronto-parallel wall must match it (docs/method.md §8), here within 10 %.
TEST(SensorModels, KinectTotalStdMatchesNguyen) {
  const auto K = camera(640, 480);
  for (double z : {1.0, 3.0, 0.8, 1.37, 2.2, 4.0}) {
    std::mt19937_64 rng(7);
    const auto depth = internal::simulateKinectDepth(wall(640, 480, z), K, &kMaterials, rng);
    const Stats s = depthStats(depth);
    const double expected = kinectAxialSigma(z, 0);
    std::printf(
        "kinect wall z=%.2f m: std %.3f mm, Nguyen %.3f mm (ratio %.3f), mean %.4f, "
        "valid %.3f\n",
        z, 1e3 * s.std, 1e3 * expected, s.std / expected, s.mean, s.valid_fraction);
    EXPECT_NEAR(s.std / expected, 1.0, 0.10) << "z = " << z;
    EXPECT_NEAR(s.mean, z, 0.5 * expected) << "unbiased at z = " << z;
    EXPECT_GT(s.valid_fraction, 0.98);
  }
}

TEST(SensorModels, KinectStdAlsoMatchesAtLowResolution) {
  // A 320×240 Kinect is a downsampled 640×480 one: the same σ_z in metres.
  const auto K = camera(320, 240);
  for (double z : {1.0, 3.0}) {
    std::mt19937_64 rng(3);
    const Stats s = depthStats(internal::simulateKinectDepth(wall(320, 240, z), K, nullptr, rng));
    EXPECT_NEAR(s.std / kinectAxialSigma(z, 0), 1.0, 0.10) << "z = " << z;
  }
}

TEST(SensorModels, KinectIncidenceRaisesNoise) {
  const auto K = camera(640, 480);
  std::mt19937_64 rng(1);
  const Stats s =
      depthStats(internal::simulateKinectDepth(wall(640, 480, 2.0, 0, 1.35f), K, &kMaterials, rng));
  EXPECT_NEAR(s.std / kinectAxialSigma(2.0, 1.35), 1.0, 0.10);
  EXPECT_GT(kinectAxialSigma(2.0, 1.35), 1.3 * kinectAxialSigma(2.0, 0));
}

TEST(SensorModels, KinectDropouts) {
  const auto K = camera(320, 240);
  auto valid = [&](const RenderedView& view) {
    std::mt19937_64 rng(11);
    return depthStats(internal::simulateKinectDepth(view, K, &kMaterials, rng)).valid_fraction;
  };
  EXPECT_GT(valid(wall(320, 240, 2.0)), 0.98);
  EXPECT_GT(valid(wall(320, 240, 2.0, 0, 1.3f)), 0.95);
  EXPECT_LT(valid(wall(320, 240, 2.0, 0, 1.45f)), 0.1) << "grazing";
  EXPECT_LT(valid(wall(320, 240, 2.0, 1)), 0.15) << "dark";
  EXPECT_LT(valid(wall(320, 240, 2.0, 2)), 0.15) << "specular";
  EXPECT_EQ(valid(wall(320, 240, 0.3f)), 0.0) << "too near";
  EXPECT_EQ(valid(wall(320, 240, 5.0f)), 0.0) << "too far";
  // Without a material table, materials cannot cause dropouts.
  std::mt19937_64 rng(11);
  EXPECT_GT(depthStats(internal::simulateKinectDepth(wall(320, 240, 2.0, 1), K, nullptr, rng))
                .valid_fraction,
            0.98);
}

/// Left half at z_left, right half at z_right.
RenderedView step(int w, int h, float z_left, float z_right) {
  RenderedView view = wall(w, h, z_left);
  for (int v = 0; v < h; ++v) {
    for (int u = w / 2; u < w; ++u) view.depth_m(u, v) = z_right;
  }
  return view;
}

double columnValid(const core::DepthImage& d, int u0, int u1) {
  size_t n = 0, valid = 0;
  for (int v = 0; v < d.height(); ++v) {
    for (int u = u0; u < u1; ++u, ++n) valid += d(u, v) > 0;
  }
  return double(valid) / n;
}

TEST(SensorModels, KinectDropsAtEdgesAndInTheProjectorShadow) {
  const int w = 320, h = 240;
  const auto K = camera(w, h);
  // Near surface on the right: the projector (to the camera's right) cannot light the far
  // surface just left of it: a shadow f·b·(1/1 − 1/2) ≈ 11 px wide at 320 px.
  std::mt19937_64 rng(5);
  const auto shadowed = internal::simulateKinectDepth(step(w, h, 2.0f, 1.0f), K, nullptr, rng);
  const double shadow_px = K.fx * 0.075 * (1.0 / 1.0 - 1.0 / 2.0);
  EXPECT_LT(columnValid(shadowed, w / 2 - int(shadow_px) + 2, w / 2 - 1), 0.1);
  EXPECT_GT(columnValid(shadowed, 20, w / 2 - int(shadow_px) - 4), 0.95);
  EXPECT_LT(columnValid(shadowed, w / 2 - 1, w / 2 + 1), 0.2) << "edge";
  // Near surface on the left: no shadow, only the edge itself drops.
  rng.seed(5);
  const auto lit = internal::simulateKinectDepth(step(w, h, 1.0f, 2.0f), K, nullptr, rng);
  EXPECT_GT(columnValid(lit, w / 2 + 3, w / 2 + int(shadow_px)), 0.95);
  EXPECT_LT(columnValid(lit, w / 2 - 1, w / 2 + 1), 0.2) << "edge";
}

TEST(SensorModels, NoisyKinectOutlierFraction) {
  const auto K = camera(640, 480);
  std::mt19937_64 rng(21);
  const auto clean = internal::simulateKinectDepth(wall(640, 480, 2.0), K, nullptr, rng);
  auto noisy = clean;
  core::Image<uint8_t> mask;
  const int count = internal::injectOutliers(&noisy, rng, &mask);
  size_t valid = 0, masked = 0, changed_masked = 0, changed_unmasked = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    if (clean.data()[i] <= 0) {
      EXPECT_EQ(noisy.data()[i], 0.f);
      EXPECT_EQ(mask.data()[i], 0);
      continue;
    }
    ++valid;
    EXPECT_GT(noisy.data()[i], 0.f);
    const bool changed = noisy.data()[i] != clean.data()[i];
    if (mask.data()[i]) {
      ++masked;
      changed_masked += changed;
    } else {
      changed_unmasked += changed;
    }
  }
  const double fraction = double(masked) / valid;
  std::printf("noisy-kinect: %zu outliers of %zu valid pixels (%.3f %%)\n", masked, valid,
              100 * fraction);
  EXPECT_EQ(size_t(count), masked);
  EXPECT_NEAR(fraction, 0.01, 0.002);
  EXPECT_EQ(changed_masked, masked);
  EXPECT_EQ(changed_unmasked, 0u);
}

// ---- stereo ------------------------------------------------------------------------------

struct StereoScore {
  double valid = 0, correct = 0;  // fractions of the matchable region
};

/// A rectified pair of a fronto-parallel wall with integer disparity d: left(u) = T(u),
/// right(u) = T(u + d), so that left pixel u matches right pixel u − d.
StereoScore scoreStereo(internal::StereoAlgorithm algorithm, bool textured, int w, int h, int d,
                        uint64_t seed) {
  const auto K = camera(w, h);
  const double baseline = 0.12;
  const double z_true = K.fx * baseline / d;
  std::mt19937_64 rng(seed);
  internal::Random random(rng);
  std::vector<float> texture(size_t(w + d) * h);
  for (float& t : texture) t = textured ? float(0.2 + 0.6 * random.uniform()) : 0.5f;
  core::Image<float> left(w, h), right(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      left(u, v) = texture[size_t(v) * (w + d) + u];
      right(u, v) = texture[size_t(v) * (w + d) + u + d];
    }
  }
  const auto l8 = internal::toGray(left, 2.0, rng);
  const auto r8 = internal::toGray(right, 2.0, rng);
  const auto depth = internal::stereoDepth(l8, r8, K.fx, baseline, algorithm);
  // Matchable region: right of the search range, inside the block border.
  const int num_disp = internal::stereoNumDisparities(K.fx, baseline);
  const int margin = 8;
  StereoScore score;
  size_t n = 0;
  for (int v = margin; v < h - margin; ++v) {
    for (int u = num_disp + margin; u < w - margin; ++u, ++n) {
      const float z = depth(u, v);
      if (z <= 0) continue;
      score.valid += 1;
      score.correct += std::abs(z - z_true) < 0.05 * z_true;
    }
  }
  score.valid /= n;
  score.correct /= n;
  return score;
}

TEST(SensorModels, StereoNeedsTexture) {
  for (auto algorithm : {internal::StereoAlgorithm::kBM, internal::StereoAlgorithm::kSGBM}) {
    const char* name = algorithm == internal::StereoAlgorithm::kBM ? "BM" : "SGBM";
    for (int w : {320, 640}) {
      const int d = 15 * w / 320;  // the same 2.34 m wall
      const StereoScore textured = scoreStereo(algorithm, true, w, w * 3 / 4, d, 1);
      const StereoScore flat = scoreStereo(algorithm, false, w, w * 3 / 4, d, 1);
      std::printf(
          "stereo %s %dx%d: textured valid %.3f correct %.3f; textureless valid %.3f "
          "correct %.3f\n",
          name, w, w * 3 / 4, textured.valid, textured.correct, flat.valid, flat.correct);
      EXPECT_GT(textured.correct, 0.8) << name << " " << w;
      EXPECT_LT(flat.correct, 0.3) << name << " " << w;
      EXPECT_GT(textured.correct, 3 * flat.correct) << name << " " << w;
    }
  }
}

TEST(SensorModels, StereoNumDisparitiesCoversHalfAMetre) {
  const int n = internal::stereoNumDisparities(292.5, 0.12);
  EXPECT_EQ(n % 16, 0);
  EXPECT_GE(n, 292.5 * 0.12 / 0.5);
  EXPECT_LT(n, 292.5 * 0.12 / 0.5 + 16);
}

TEST(SensorModels, StereoRejectsMismatchedImages) {
  EXPECT_THROW(internal::stereoDepth(core::GrayImage(64, 48), core::GrayImage(32, 48), 50, 0.1,
                                     internal::StereoAlgorithm::kBM),
               std::invalid_argument);
}

// ---- mono, ToF ---------------------------------------------------------------------------

double maxAbsLaplacian(const core::DepthImage& d, int margin) {
  double worst = 0;
  for (int v = margin; v < d.height() - margin; ++v) {
    for (int u = margin; u < d.width() - margin; ++u) {
      if (d(u, v) <= 0 || d(u - 1, v) <= 0 || d(u + 1, v) <= 0 || d(u, v - 1) <= 0 ||
          d(u, v + 1) <= 0) {
        continue;
      }
      const double lap = d(u - 1, v) + d(u + 1, v) + d(u, v - 1) + d(u, v + 1) - 4 * d(u, v);
      worst = std::max(worst, std::abs(lap));
    }
  }
  return worst;
}

TEST(SensorModels, MonoIsSmoothWithHolesOnlyWhereNothingWasHit) {
  RenderedView view = step(320, 240, 1.5f, 3.0f);
  for (int v = 0; v < 20; ++v) {
    for (int u = 0; u < 320; ++u) view.depth_m(u, v) = 0;  // nothing hit (e.g. a window)
  }
  std::mt19937_64 rng(2);
  const auto mono = internal::simulateMonoDepth(view.depth_m, rng);
  const double in = maxAbsLaplacian(view.depth_m, 2), out = maxAbsLaplacian(mono, 2);
  std::printf("mono: max |laplacian| %.4f -> %.4f\n", in, out);
  EXPECT_LT(out, 0.05 * in);
  for (size_t i = 0; i < mono.size(); ++i) {
    EXPECT_EQ(mono.data()[i] > 0, view.depth_m.data()[i] > 0);
  }
  // The edge is blurred: a few pixels beside it are between the two depths.
  const float beside = mono(320 / 2 - 2, 120);
  EXPECT_GT(beside, 1.5f * 1.15f);
}

TEST(SensorModels, MonoHasPerFrameScaleError) {
  std::mt19937_64 rng(4);
  const auto view = wall(160, 120, 2.0f);
  std::vector<double> ratios;
  for (int f = 0; f < 60; ++f) {
    double scale = 0;
    const auto mono = internal::simulateMonoDepth(view.depth_m, rng, {}, &scale);
    const double ratio = depthStats(mono).mean / 2.0;
    EXPECT_NEAR(ratio, scale, 0.03);
    ratios.push_back(ratio);
  }
  const double mean = std::accumulate(ratios.begin(), ratios.end(), 0.0) / ratios.size();
  double var = 0;
  for (double r : ratios) var += (r - mean) * (r - mean);
  const double std = std::sqrt(var / ratios.size());
  std::printf("mono scale over 60 frames: mean %.4f std %.4f\n", mean, std);
  EXPECT_NEAR(mean, 1.0, 0.03);
  EXPECT_GT(std, 0.03);
  EXPECT_LT(std, 0.08);
}

TEST(SensorModels, TofHasRangeNoiseAndFlyingPixels) {
  const auto view = step(320, 240, 1.0f, 3.0f);
  std::mt19937_64 rng(9);
  const auto tof = internal::simulateTofDepth(view.depth_m, rng);
  // Range noise away from the edge.
  core::DepthImage left(100, 240);
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u < 100; ++u) left(u, v) = tof(u + 20, v);
  }
  const Stats s = depthStats(left);
  EXPECT_NEAR(s.std, 0.01 + 0.005 * 1.0, 0.0015);
  // Flying pixels: at the edge, depths far from both surfaces.
  int flying = 0;
  for (int v = 0; v < 240; ++v) {
    for (int u = 158; u < 162; ++u) {
      const float z = tof(u, v);
      flying += z > 1.2f && z < 2.8f;
    }
  }
  EXPECT_GT(flying, 240);
}

// ---- segmentation ------------------------------------------------------------------------

core::LabelImage boxesLabels(int w, int h) {
  core::LabelImage labels(w, h, 1, 2);
  auto fill = [&](int u0, int v0, int u1, int v1, uint16_t l) {
    for (int v = v0; v < v1; ++v) {
      for (int u = u0; u < u1; ++u) labels(u, v) = l;
    }
  };
  fill(0, 180, w, h, 1);                  // floor
  fill(30, 60, 120, 200, 5);              // bed
  fill(180, 100, 260, 190, 7);            // table
  fill(200, 40, 240, 80, 8);              // tv
  fill(280, 0, 320, 60, core::kNoLabel);  // window: nothing hit
  return labels;
}

bool nearBoundary(const core::LabelImage& truth, int u, int v, int r) {
  for (int dv = -r; dv <= r; ++dv) {
    for (int du = -r; du <= r; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= truth.width() || vv >= truth.height()) continue;
      if (truth(uu, vv) != truth(u, v) && truth(uu, vv) != core::kNoLabel) return true;
    }
  }
  return false;
}

TEST(SensorModels, SegmentationCorruptionIsSmallAndDeterministic) {
  const auto truth = boxesLabels(320, 240);
  int frames_with_changes = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(seed);
    const auto out = corruptSegmentation(truth, 11, rng);
    size_t changed = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      changed += out.data()[i] != truth.data()[i];
      if (truth.data()[i] == core::kNoLabel) {
        EXPECT_EQ(out.data()[i], core::kNoLabel);
      }
      if (out.data()[i] != core::kNoLabel) {
        EXPECT_LT(out.data()[i], 11);
      }
    }
    const double fraction = double(changed) / truth.size();
    EXPECT_GT(fraction, 0.01) << seed;
    EXPECT_LT(fraction, 0.15) << seed;
    frames_with_changes += changed > 0;
    std::mt19937_64 again(seed);
    EXPECT_EQ(corruptSegmentation(truth, 11, again).storage(), out.storage());
  }
  std::mt19937_64 a(1), b(2);
  EXPECT_NE(corruptSegmentation(truth, 11, a).storage(),
            corruptSegmentation(truth, 11, b).storage());
}

TEST(SensorModels, SegmentationBoundaryErrorsStayNearBoundaries) {
  const auto truth = boxesLabels(320, 240);
  internal::SegmentationNoise noise;
  noise.blob_probability = 0;
  size_t changed = 0, unlabelled = 0;
  for (uint64_t seed = 0; seed < 5; ++seed) {
    std::mt19937_64 rng(seed);
    const auto out = internal::corruptSegmentation(truth, 11, rng, noise);
    for (int v = 0; v < 240; ++v) {
      for (int u = 0; u < 320; ++u) {
        if (out(u, v) == truth(u, v)) continue;
        ++changed;
        unlabelled += out(u, v) == core::kNoLabel;
        ASSERT_TRUE(nearBoundary(truth, u, v, noise.max_boundary_shift_px)) << u << "," << v;
      }
    }
  }
  EXPECT_GT(changed, 0u);
  EXPECT_GT(unlabelled, 0u);
  EXPECT_LT(unlabelled, changed);
}

TEST(SensorModels, SegmentationBlobsAreBoundedConfusions) {
  const core::LabelImage truth(320, 240, 1, 3);  // no boundaries: only blobs change pixels
  internal::SegmentationNoise noise;
  noise.blob_probability = 1;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    std::mt19937_64 rng(seed);
    const auto out = internal::corruptSegmentation(truth, 11, rng, noise);
    size_t changed = 0;
    for (uint16_t l : out.storage()) {
      changed += l != 3;
      if (l != 3) {
        EXPECT_LT(l, 11);
      }
    }
    EXPECT_GT(changed, 0u);
    EXPECT_LE(double(changed) / truth.size(), 0.15);
  }
}

// ---- determinism, specs ------------------------------------------------------------------

TEST(SensorModels, EveryModelIsDeterministicForASeed) {
  const auto K = camera(160, 120);
  const auto view = step(160, 120, 1.2f, 2.5f);
  auto run = [&](uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::vector<std::vector<float>> out;
    out.push_back(internal::simulateKinectDepth(view, K, &kMaterials, rng).storage());
    auto noisy = internal::simulateKinectDepth(view, K, &kMaterials, rng);
    internal::injectOutliers(&noisy, rng, nullptr);
    out.push_back(noisy.storage());
    out.push_back(internal::simulateMonoDepth(view.depth_m, rng).storage());
    out.push_back(internal::simulateTofDepth(view.depth_m, rng).storage());
    const auto gray = internal::toGray(view.intensity, 2.0, rng);
    out.emplace_back(gray.storage().begin(), gray.storage().end());
    const auto labels = corruptSegmentation(view.labels, 11, rng);
    out.emplace_back(labels.storage().begin(), labels.storage().end());
    return out;
  };
  const auto a = run(42), b = run(42), c = run(43);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << "output " << i;
    if (i < 5) {
      EXPECT_NE(a[i], c[i]) << "output " << i;
    }
  }
  // Stereo matching itself is deterministic on the same pair.
  std::mt19937_64 image_rng(1);
  const auto l = internal::toGray(view.intensity, 2.0, image_rng);
  for (auto algorithm : {internal::StereoAlgorithm::kBM, internal::StereoAlgorithm::kSGBM}) {
    EXPECT_EQ(internal::stereoDepth(l, l, K.fx, 0.12, algorithm).storage(),
              internal::stereoDepth(l, l, K.fx, 0.12, algorithm).storage());
  }
}

TEST(SensorModels, DefaultSpecs) {
  EXPECT_EQ(sensorModels().size(), 8u);
  for (const auto& model : sensorModels()) {
    const SensorSpec spec = defaultSensorSpec(model, 640, 480);
    EXPECT_EQ(spec.name, model);
    EXPECT_EQ(spec.model, model);
    EXPECT_DOUBLE_EQ(spec.intrinsics.fx, 585.0);
    EXPECT_DOUBLE_EQ(spec.intrinsics.fy, 585.0);
    EXPECT_DOUBLE_EQ(spec.intrinsics.cx, 319.5);
    EXPECT_DOUBLE_EQ(spec.intrinsics.cy, 239.5);
    EXPECT_EQ(spec.intrinsics.width, 640);
    EXPECT_EQ(spec.frame_step, 1);
  }
  const SensorSpec small = defaultSensorSpec("kinect");
  EXPECT_EQ(small.intrinsics.width, 320);
  EXPECT_DOUBLE_EQ(small.intrinsics.fx, 292.5);
  EXPECT_DOUBLE_EQ(small.intrinsics.cx, 159.5);
  EXPECT_DOUBLE_EQ(small.frame_rate_hz, 30);
  EXPECT_DOUBLE_EQ(small.stereo_baseline_m, 0);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("stereo-sgbm").stereo_baseline_m, 0.12);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("stereo-bm").frame_rate_hz, 15);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("stereo-net").stereo_baseline_m, 0.12);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("stereo-net").frame_rate_hz, 15);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("mono").frame_rate_hz, 10);
  EXPECT_DOUBLE_EQ(defaultSensorSpec("tof").frame_rate_hz, 30);
  try {
    defaultSensorSpec("lidar");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lidar"), std::string::npos);
    for (const auto& model : sensorModels()) EXPECT_NE(what.find(model), std::string::npos);
  }
}

// ---- end to end through the renderer ----------------------------------------------------

using test::addTriangle;

void addBox(Scene& s, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int label,
            int material) {
  auto p = [&](int i) {
    return Eigen::Vector3f(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                           i & 4 ? hi.z() : lo.z());
  };
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    addTriangle(s, p(q[0]), p(q[1]), p(q[2]), label, material);
    addTriangle(s, p(q[0]), p(q[2]), p(q[3]), label, material);
  }
}

/// A 4 m × 4 m × 2.6 m room (the inside of a box) with a textured wall, a textureless wall,
/// a dark cabinet, a glossy TV and a table.
Scene boxRoom() {
  Scene s;
  s.classes = {"ceiling", "floor", "wall", "window",    "chair",  "bed",
               "sofa",    "table", "tvs",  "furniture", "objects"};
  Material textured;
  textured.albedo = 0.6f;
  textured.texture_contrast = 0.6f;
  textured.texture_scale_m = 0.03f;
  textured.seed = 3;
  Material plain;
  plain.texture_contrast = 0;
  Material dark = textured;
  dark.albedo = 0.05f;
  Material glossy = textured;
  glossy.specular = true;
  s.materials = {textured, plain, dark, glossy};
  addBox(s, {0, 0, 0}, {4, 4, 2.6f}, 2, 0);               // walls, floor, ceiling: textured
  addBox(s, {3.98f, 0, 0}, {4, 4, 2.6f}, 2, 1);           // a textureless lining on the x = 4 wall
  addBox(s, {2.5f, 2.6f, 0}, {3.3f, 3.2f, 0.75f}, 7, 0);  // table
  addBox(s, {2.8f, 0.6f, 0}, {3.4f, 1.2f, 1.2f}, 9, 2);   // dark cabinet
  addBox(s, {3.6f, 1.6f, 1.0f}, {3.7f, 2.4f, 1.6f}, 8, 3);  // glossy TV
  s.footprint = {Eigen::Vector4f(0, 0, 4, 4)};
  return s;
}

TEST(SensorModels, SimulateFrameEndToEnd) {
  const Scene scene = boxRoom();
  const Renderer renderer(scene);
  const auto pose = test::lookAt({0.6, 2.0, 1.3}, {4.0, 2.0, 1.0});
  RenderRequest all;
  const RenderedView truth =
      renderer.render(defaultSensorSpec("perfect", 160, 120).intrinsics, pose, all);
  for (const std::string& model : sensorModels()) {
    SCOPED_TRACE(model);
    const SensorSpec spec = defaultSensorSpec(model, 160, 120);
    std::mt19937_64 rng(17);
    core::Image<uint8_t> mask;
    const core::Frame frame = simulateFrame(spec, renderer, pose, rng, &mask, &scene);
    EXPECT_NO_THROW(core::validateFrame(frame, 160, 120, model));
    EXPECT_EQ(frame.T_world_camera.translation(), pose.translation());
    EXPECT_EQ(frame.intensity.width(), 160);
    EXPECT_EQ(frame.labels.width(), 160);
    EXPECT_EQ(mask.width(), 160);
    EXPECT_EQ(frame.right_intensity.empty(), spec.stereo_baseline_m == 0);
    // Deterministic for the seed.
    std::mt19937_64 again(17);
    EXPECT_EQ(simulateFrame(spec, renderer, pose, again, nullptr, &scene).depth_m.storage(),
              frame.depth_m.storage());
    // Most pixels are measured, and near the truth (mono: up to its scale error).
    size_t valid = 0, close = 0, outliers = 0;
    for (size_t i = 0; i < truth.depth_m.size(); ++i) {
      const float z = frame.depth_m.data()[i], t = truth.depth_m.data()[i];
      outliers += mask.data()[i];
      if (z <= 0) continue;
      ++valid;
      close += std::abs(z - t) < 0.05 * t;
    }
    const double valid_fraction = double(valid) / truth.depth_m.size();
    const double close_fraction = valid ? double(close) / valid : 0;
    std::printf("%-12s valid %.3f, within 5 %% of truth %.3f, outliers %zu\n", model.c_str(),
                valid_fraction, close_fraction, outliers);
    // Stereo misses its unmatched left band and the textureless wall (tested below).
    const bool stereo = spec.stereo_baseline_m > 0;
    EXPECT_GT(valid_fraction, stereo ? 0.15 : 0.5);
    if (model != "mono" && !stereo) {
      EXPECT_GT(close_fraction, 0.85);
    }
    EXPECT_EQ(outliers > 0, model == "noisy-kinect");
    if (model == "perfect") {
      EXPECT_EQ(frame.depth_m.storage(), truth.depth_m.storage());
      EXPECT_EQ(frame.labels.storage(), truth.labels.storage());
    }
  }
}

// Stereo on the rendered room: on the textured walls (material 0) the matchers recover the
// depth; on the textureless lining of the far wall (material 1) they mostly fail.
TEST(SensorModels, RenderedStereoFailsOnTexturelessWalls) {
  const Scene scene = boxRoom();
  const Renderer renderer(scene);
  for (const std::string model : {"stereo-bm", "stereo-sgbm"}) {
    const SensorSpec spec = defaultSensorSpec(model, 320, 240);
    const int num_disp = internal::stereoNumDisparities(spec.intrinsics.fx, 0.12);
    double correct[2] = {}, valid[2] = {}, n[2] = {};
    for (int f = 0; f < 4; ++f) {
      const auto pose = test::lookAt({0.6, 1.5 + 0.3 * f, 1.3}, {4.0, 2.0, 1.0 + 0.1 * f});
      const RenderedView truth = renderer.render(spec.intrinsics, pose);
      std::mt19937_64 rng(f);
      const core::Frame frame = simulateFrame(spec, renderer, pose, rng, nullptr, &scene);
      for (int v = 8; v < 232; ++v) {
        for (int u = num_disp + 8; u < 312; ++u) {
          const uint16_t m = truth.material(u, v);
          if (m > 1) continue;
          const float z = frame.depth_m(u, v), t = truth.depth_m(u, v);
          n[m] += 1;
          valid[m] += z > 0;
          correct[m] += z > 0 && std::abs(z - t) < 0.05 * t;
        }
      }
    }
    std::printf(
        "%s rendered room: textured valid %.3f correct %.3f; textureless valid %.3f "
        "correct %.3f\n",
        model.c_str(), valid[0] / n[0], correct[0] / n[0], valid[1] / n[1], correct[1] / n[1]);
    EXPECT_GT(correct[0] / n[0], 0.7) << model;
    EXPECT_GT(correct[0] / n[0], 2 * correct[1] / n[1]) << model;
  }
}

// The learned-stereo-like model: dense on both walls (a network regresses everywhere), accurate
// on texture, several times less so where there is none.
TEST(SensorModels, StereoNetIsDenseWithErrorsThatGrowWithoutTexture) {
  const Scene scene = boxRoom();
  const Renderer renderer(scene);
  const SensorSpec spec = defaultSensorSpec("stereo-net", 320, 240);
  double valid[2] = {}, correct[2] = {}, abs_rel[2] = {}, n[2] = {};
  for (int f = 0; f < 4; ++f) {
    const auto pose = test::lookAt({0.6, 1.5 + 0.3 * f, 1.3}, {4.0, 2.0, 1.0 + 0.1 * f});
    const RenderedView truth = renderer.render(spec.intrinsics, pose);
    std::mt19937_64 rng(f);
    const core::Frame frame = simulateFrame(spec, renderer, pose, rng, nullptr, &scene);
    EXPECT_FALSE(frame.right_intensity.empty());
    for (int v = 8; v < 232; ++v) {
      for (int u = 8; u < 312; ++u) {
        const uint16_t m = truth.material(u, v);
        if (m > 1) continue;
        // Away from depth edges, where the disparity is smoothed across on purpose.
        const float t = truth.depth_m(u, v);
        if (std::abs(truth.depth_m(u + 6, v) - t) > 0.02f * t || std::abs(truth.depth_m(u - 6, v) - t) > 0.02f * t ||
            std::abs(truth.depth_m(u, v + 6) - t) > 0.02f * t || std::abs(truth.depth_m(u, v - 6) - t) > 0.02f * t)
          continue;
        const float z = frame.depth_m(u, v);
        n[m] += 1;
        valid[m] += z > 0;
        if (z <= 0) continue;
        correct[m] += std::abs(z - t) < 0.05 * t;
        abs_rel[m] += std::abs(z - t) / t;
      }
    }
  }
  std::printf("stereo-net rendered room: textured valid %.3f correct %.3f mean |rel| %.4f; textureless "
              "valid %.3f correct %.3f mean |rel| %.4f\n",
              valid[0] / n[0], correct[0] / n[0], abs_rel[0] / valid[0], valid[1] / n[1], correct[1] / n[1],
              abs_rel[1] / valid[1]);
  EXPECT_GT(valid[0] / n[0], 0.99);
  EXPECT_GT(valid[1] / n[1], 0.99);
  EXPECT_GT(correct[0] / n[0], 0.95);
  EXPECT_GT(abs_rel[1] / valid[1], 2.5 * abs_rel[0] / valid[0]);
}

TEST(SensorModels, KinectDropsOnTheDarkAndGlossySurfacesOfARenderedScene) {
  const Scene scene = boxRoom();
  const Renderer renderer(scene);
  const auto pose = test::lookAt({0.6, 2.0, 1.3}, {4.0, 2.0, 1.0});
  const SensorSpec spec = defaultSensorSpec("kinect", 160, 120);
  const RenderedView truth = renderer.render(spec.intrinsics, pose);
  std::mt19937_64 rng(5);
  const core::Frame frame = simulateFrame(spec, renderer, pose, rng, nullptr, &scene);
  size_t n[4] = {}, valid[4] = {};
  for (size_t i = 0; i < truth.depth_m.size(); ++i) {
    const uint16_t m = truth.material.data()[i];
    if (m >= 4) continue;
    ++n[m];
    valid[m] += frame.depth_m.data()[i] > 0;
  }
  ASSERT_GT(n[2], 50u);
  ASSERT_GT(n[3], 50u);
  EXPECT_GT(double(valid[0]) / n[0], 0.8);
  EXPECT_LT(double(valid[2]) / n[2], 0.3) << "dark";
  EXPECT_LT(double(valid[3]) / n[3], 0.3) << "glossy";
}

// Per-frame cost at the simulator's default 320×240, rendering included (printed for the
// record; the bound only catches gross regressions).
TEST(SensorModels, PerFrameCost) {
  const Scene scene = boxRoom();
  const Renderer renderer(scene);
  for (const std::string& model : sensorModels()) {
    const SensorSpec spec = defaultSensorSpec(model, 320, 240);
    std::mt19937_64 rng(1);
    const int frames = 10;
    const auto start = std::chrono::steady_clock::now();
    for (int f = 0; f < frames; ++f) {
      const auto pose = test::lookAt({0.6 + 0.1 * f, 2.0, 1.3}, {4.0, 2.0 - 0.1 * f, 1.0});
      simulateFrame(spec, renderer, pose, rng, nullptr, &scene);
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count() /
        frames;
    std::printf("%-12s %.1f ms per 320x240 frame\n", model.c_str(), ms);
    EXPECT_LT(ms, 500) << model;
  }
}

}  // namespace
}  // namespace semfuse::sim
