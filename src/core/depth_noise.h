#pragma once
/// @file Axial depth noise as fusion weights: the inverse-variance weight of a measurement, and
/// noise that grows as a quadratic in depth (every noise model of the simulator, docs/simulator.md,
/// has that form), which a model can carry without knowing the sensor models.

#include <algorithm>
#include <array>

namespace semfuse::core {

/// The σ at which the inverse-variance weight is 1 (a Kinect at ~1.5 m): weights stay near 1
/// where the data terms are of the usual size.
constexpr double kReferenceDepthSigmaM = 0.01;

/// (σ_ref / σ)² for a measurement of axial noise σ (metres).
inline double inverseVarianceWeight(double sigma_m) {
  const double r = kReferenceDepthSigmaM / sigma_m;
  return r * r;
}

/// σ_z(D) = c[0] + c[1]·D + c[2]·D² (metres).
using DepthSigmaPolynomial = std::array<double, 3>;

/// Depths below 1 mm count as 1 mm, as the sensor models do.
inline double clampedDepth(double depth_m) { return std::max(depth_m, 1e-3); }

inline double depthSigma(const DepthSigmaPolynomial& c, double depth_m) {
  const double d = clampedDepth(depth_m);
  return c[0] + d * (c[1] + d * c[2]);
}

}  // namespace semfuse::core
