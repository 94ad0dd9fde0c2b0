#pragma once
/// @file Per-voxel features of one sensor's raw data (docs/method.md §3, paper §3.1), the input
/// of that sensor's confidence network.

#include "core/grid.h"

#include <cstdint>
#include <vector>

namespace semfuse::core {

/// The m = 15 features, in this order (docs/model.md):
///   0–8   3×3 depth patch around the voxel's projection, each (D − z)/δ clamped to [−3, 3]
///         (row-major, u fastest); a pixel without valid depth counts as +3 ("nothing here");
///   9, 10 mean and std of the intensity gradient norm over the 3×3 patch (grey levels/pixel);
///   11,12 mean and std, over the frames observing the voxel, of the NCC of the 5×5 patches at
///         the voxel's projections into the left and right images (stereo sensors; 0 otherwise);
///   13    1 where the pixel the voxel projects to is isolated — its depth differs from every
///         valid 8-neighbour's by more than kIsolatedDepthFraction of its own — else 0;
///   14    the measured depth D at the voxel's projection (metres).
/// Features 0–10, 13 and 14 are averaged over the frames that observe the voxel (the updates
/// counted by SemanticVolume::count), so feature 13 is the fraction of a voxel's observations
/// made through isolated pixels: a sensor's outliers are, a true depth edge agrees with some
/// neighbour. Feature 14 is what depth-dependent noise models (1/σ_z(D)²) weigh by.
constexpr int kNumFeatures = 15;
constexpr float kIsolatedDepthFraction = 0.05f;

/// A contiguous group of the features: the paper's ablation groups d, g and n.
struct FeatureGroup {
  const char* name;  ///< "d", "g", "n" (as in --features d,g,n)
  int first;         ///< index of its first feature
  int size;
};
constexpr FeatureGroup kDepthPatchFeatures{"d", 0, 9};  ///< the 3×3 depth patch
constexpr FeatureGroup kGradientFeatures{"g", 9, 2};    ///< gradient-norm mean and std
constexpr FeatureGroup kNccFeatures{"n", 11, 2};        ///< stereo NCC mean and std
constexpr FeatureGroup kIsolationFeatures{"o", 13, 1};  ///< fraction through isolated pixels
constexpr FeatureGroup kMeasuredDepthFeatures{"z", 14, 1};  ///< mean measured depth
static_assert(kMeasuredDepthFeatures.first + kMeasuredDepthFeatures.size == kNumFeatures,
              "groups cover the features");

struct FeatureVolume {
  Grid grid;
  std::vector<float> sum;     ///< numVoxels × kNumFeatures; NCC: [11] sum, [12] sum of squares
  std::vector<uint32_t> count;  ///< observations per voxel
  std::vector<uint32_t> ncc_count;  ///< observations with a valid NCC (stereo)

  FeatureVolume() = default;
  explicit FeatureVolume(const Grid& g)
      : grid(g), sum(static_cast<size_t>(g.numVoxels()) * kNumFeatures, 0.f),
        count(static_cast<size_t>(g.numVoxels()), 0u),
        ncc_count(static_cast<size_t>(g.numVoxels()), 0u) {}

  /// The features proper (means and the NCC std), numVoxels × kNumFeatures; 0 where unobserved.
  std::vector<float> features() const;
  /// The mean measured depth of the observing frames per voxel (feature 14), the depth
  /// hand-crafted weightings (1/σ_z(D)², 1/D²) take; 0 where unobserved.
  std::vector<float> meanDepth() const;
};

}  // namespace semfuse::core
