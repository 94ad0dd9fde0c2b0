#pragma once
/// @file One watertight surface per semantic class of a labelled volume, and the fused TSDF's
/// zero level coloured by class: the meshes every result writes.

#include "core/grid.h"
#include "core/label_set.h"
#include "core/label_volume.h"
#include "core/triangle_mesh.h"
#include "core/tsdf_volume.h"

#include <functional>
#include <vector>

namespace semfuse::mesh {

struct ClassSurface {
  int label = 0;  ///< class index (never the free label)
  core::TriangleMesh mesh;  ///< painted in the class colour (core::labelColor)
};

/// For each class present in `labels` (in class order), the watertight surface enclosing its
/// voxels (labelSurface). Classes without voxels get no surface.
std::vector<ClassSurface> labelClassSurfaces(const core::LabelVolume& labels,
                                             const core::LabelSet& label_set);

/// For each class present in `labels` (the argmax of `probabilities`, numVoxels × K, label
/// fastest), the surface p = 0.5 of its probability (probabilitySurface); classes whose
/// surface comes out empty are left out.
std::vector<ClassSurface> probabilityClassSurfaces(const std::vector<float>& probabilities,
                                                   const core::LabelVolume& labels,
                                                   const core::LabelSet& label_set);

/// The zero level of `tsdf` over its observed voxels (weight > 0), each vertex coloured by the
/// class with the lowest cost in `data_term` (numVoxels × K) at its nearest voxel.
/// `edge_ids` as in marchingCubes.
core::TriangleMesh classColouredTsdfSurface(const core::TsdfVolume& tsdf,
                                            const std::vector<float>& data_term,
                                            const core::LabelSet& label_set,
                                            std::vector<int64_t>* edge_ids = nullptr);
/// The same with the class of lowest cost given per voxel (index in the TSDF's grid) by
/// `best_class`, asked only at the vertices' nearest voxels.
core::TriangleMesh classColouredTsdfSurface(const core::TsdfVolume& tsdf,
                                            const std::function<int(int64_t voxel)>& best_class,
                                            const core::LabelSet& label_set,
                                            std::vector<int64_t>* edge_ids = nullptr);

}  // namespace semfuse::mesh
