#pragma once
/// @file Hand-crafted sensor weightings, the baselines learned confidences are measured against
/// (docs/model.md): a standard-fusion network fed Σ_s w_s f_s / Σ_s w_s with w_s from a noise
/// model instead of the uniform mean.

#include "core/dataset.h"
#include "core/depth_noise.h"
#include "core/scene_volumes.h"

#include <string>

namespace semfuse::pipeline {

enum class FusionWeighting {
  kModel,                ///< what the model does: the uniform mean (standard) or its confidences (learned)
  kInverseVariance,      ///< w_s = (σ_ref / σ_s(D̄_s))², σ_s the sensor model's depth noise (sim::depthSigma, core::inverseVarianceWeight)
  kInverseDepthSquared,  ///< w_s = (1 m / D̄_s)²
};

/// "model", "inverse-variance", "inverse-depth"; throws std::invalid_argument otherwise.
FusionWeighting parseFusionWeighting(const std::string& s);
std::string toString(FusionWeighting w);

/// Sets every sensor's SensorVolumes::weight from its mean measured depth D̄_s per voxel
/// (SensorVolumes::mean_depth: fuse with features) and, for kInverseVariance, the noise model of
/// its `dataset` sensor (SensorInfo::model, focal length, baseline); 0 where the sensor did not
/// observe the voxel. σ_ref = 1 cm only scales the weights (the fusion is a ratio). kModel clears
/// them. Throws std::invalid_argument for a sensor without mean depths or without a noise model.
void applyFusionWeighting(core::SceneVolumes& scene, const core::Dataset& dataset, FusionWeighting weighting);

/// The noise model of a sensor (sim::depthSigma of its model, focal length and baseline) as the
/// quadratic σ_z(D) a model with an inverse-variance confidence prior carries
/// (nn::ModelConfig::depth_sigma). Throws std::invalid_argument for a sensor without a noise
/// model, or one that is not a quadratic in depth.
core::DepthSigmaPolynomial depthSigmaPolynomial(const core::SensorInfo& info);

}  // namespace semfuse::pipeline
