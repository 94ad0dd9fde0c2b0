#pragma once
/// @file Combining per-sensor data terms and turning a data term into labels.

#include "core/block_volume.h"
#include "core/label_volume.h"
#include "core/semantic_volume.h"
#include "core/tsdf_volume.h"

#include <vector>

namespace semfuse::fusion {

/// The paper's "standard" fusion: per voxel, the uniform mean of the normalised data terms
/// f_s / max(n_s, 1) of the sensors that observed it (n_s > 0); 0 where none did. Sensors must
/// share grid and K. Returns numVoxels × K values.
std::vector<float> uniformDataTerm(const std::vector<const core::SemanticVolume*>& sensors);

/// uniformDataTerm of the sensors' voxel blocks on `grid` (a box of their shared lattice): the
/// same values as for their dense copies semantic(grid), without making those copies. When
/// `observed` is given it receives the voxels observed by any sensor (observedMask).
std::vector<float> uniformDataTerm(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid,
                                   std::vector<uint8_t>* observed = nullptr);
/// The z-slices [z0, z0 + nz) of that data term, into `out` (nz·ny·nx × K): pieces of a grid
/// too large to hold the whole data term of (`fuse` writes it to volumes.npz so).
void uniformDataTermSlices(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid, int z0,
                           int nz, float* out);

/// The class (free space left out) of lowest uniformDataTerm cost at lattice voxel `voxel` of
/// the sensors' blocks, the first on ties — what that data term on any box holding the voxel
/// gives there, bit for bit, without building it (class 0 where no sensor observed the voxel).
int uniformBestClass(const std::vector<const core::BlockVolume*>& sensors, const Eigen::Vector3i& voxel);

/// Per voxel, the weight-averaged TSDF of the sensors (weights summed); sensors share the grid.
core::TsdfVolume weightedTsdf(const std::vector<const core::TsdfVolume*>& sensors);

/// Voxels observed by at least one sensor (1) or none (0).
std::vector<uint8_t> observedMask(const std::vector<const core::SemanticVolume*>& sensors);

/// The paper's "input" labelling: per voxel the label of lowest cost (negative cost is evidence
/// for a label; ties go to the lower label). An observed voxel where no label has negative cost
/// (e.g. just in front of a surface, where only the observed class has a positive cost) is
/// free space; kUnknownLabel where `observed` is 0.
core::LabelVolume argminLabels(const std::vector<float>& data_term, int num_labels,
                               const core::Grid& grid, const std::vector<uint8_t>& observed);
/// argminLabels of uniformDataTerm(sensors, grid) and its observed voxels, computed slab by
/// slab without holding the whole data term.
core::LabelVolume uniformArgminLabels(const std::vector<const core::BlockVolume*>& sensors, const core::Grid& grid);

}  // namespace semfuse::fusion
