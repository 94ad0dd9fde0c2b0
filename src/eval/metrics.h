#pragma once
/// @file Reconstruction metrics against a ground-truth label volume (docs/method.md §7;
/// definitions in docs/metrics.md).

#include "core/label_set.h"
#include "core/label_volume.h"
#include "core/triangle_mesh.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::eval {

struct ClassScore {
  std::string name;
  int64_t gt_voxels = 0;    ///< ground-truth voxels of the class
  int64_t pred_voxels = 0;  ///< predicted voxels of the class (where GT is known)
  double iou = 0;           ///< |P ∩ G| / |P ∪ G|; NaN-free: 0 when the union is empty
};

struct VolumeMetrics {
  int64_t gt_occupied = 0, gt_free = 0, gt_unknown = 0;
  double semantic_accuracy = 0;   ///< SA: correctly labelled among GT-occupied voxels
  double free_accuracy = 0;       ///< FA: labelled free among GT-free voxels
  int64_t observed_occupied = 0;  ///< GT-occupied voxels inside the band of an observation
  double sa_observed = 0;         ///< SA over those
  int64_t gt_surface = 0;         ///< GT occupied voxels on the boundary of the occupied regions
  double completion_tp_rate = 0;  ///< GT surface voxels reconstructed as occupied
  double surface_distance_vox = 0;  ///< mean distance, reconstructed → GT surface voxels
  std::vector<ClassScore> classes;  ///< per semantic class (free space excluded)
  double miou = 0;                  ///< mean IoU over classes present in GT
};

/// Compares `pred` with `gt` voxel by voxel; both must share the grid (std::invalid_argument
/// otherwise). Labels index `labels` (free = K − 1); GT voxels labelled kUnknownLabel are
/// excluded everywhere; a predicted kUnknownLabel (unobserved) counts as wrong. `observed`
/// (optional, per voxel) marks voxels inside the band of at least one observation.
VolumeMetrics evaluateVolumes(const core::LabelVolume& pred, const core::LabelVolume& gt,
                              const core::LabelSet& labels,
                              const std::vector<uint8_t>* observed = nullptr);

struct MeshMetrics {
  double threshold_m = 0;
  double accuracy_m = 0;      ///< mean distance from predicted-surface samples to the GT surface
  double completeness_m = 0;  ///< mean distance from GT-surface samples to the predicted surface
  double precision = 0;       ///< fraction of predicted samples within the threshold
  double recall = 0;          ///< fraction of GT samples within the threshold
  double fscore = 0;
  size_t samples = 0;
};

/// Samples `samples` points uniformly by area on each mesh (seeded) and measures the
/// nearest-neighbour distances both ways. Throws std::invalid_argument on an empty mesh.
MeshMetrics evaluateMeshes(const core::TriangleMesh& pred, const core::TriangleMesh& gt,
                           double threshold_m, size_t samples = 200000, uint64_t seed = 0);

/// Points uniformly distributed by area on the mesh (deterministic for the seed).
std::vector<Eigen::Vector3f> samplePoints(const core::TriangleMesh& mesh, size_t count,
                                          uint64_t seed);

}  // namespace semfuse::eval
