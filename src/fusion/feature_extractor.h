#pragma once
/// @file Extraction of the per-voxel sensor features (core/feature_volume.h) from one frame.

#include "core/camera.h"
#include "core/feature_volume.h"
#include "core/frame.h"
#include "fusion/semantic_tsdf_integrator.h"

namespace semfuse::fusion {

/// Visits the voxels the integrator with the same options updates for this frame (band and
/// free space in front of it) and accumulates their 15 features. Per frame it precomputes the
/// intensity gradient norm (central differences) and its 3×3 mean/std by box filters, and which
/// pixels are isolated (core/feature_volume.h, feature 13); the NCC
/// between the left 5×5 patch at the voxel's projection (u, v) and the right one at
/// (u − f·b/z, v) is computed per voxel for frames with a right image and a positive
/// `stereo_baseline_m`. Parallel over blocks, thread-count independent.
class FeatureExtractor {
 public:
  explicit FeatureExtractor(const IntegratorOptions& options = {}) : options_(options) {}

  /// Throws std::invalid_argument when the depth size does not match the intrinsics, or the
  /// frame has a right image but `stereo_baseline_m` is not positive.
  void extract(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics,
               double stereo_baseline_m, core::FeatureVolume* features) const;
  /// The same into the feature tier of the blocks `blocks` of a volume with features enabled,
  /// after SemanticTsdfIntegrator::allocate (whose integrate() counts the observations).
  void extract(const core::Frame& frame, const core::PinholeIntrinsics& intrinsics, double stereo_baseline_m,
               core::BlockVolume* volume, const FrameBlocks& blocks, const VoxelBox* crop = nullptr) const;

 private:
  IntegratorOptions options_;
};

}  // namespace semfuse::fusion
