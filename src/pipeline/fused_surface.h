#pragma once
/// @file The fused TSDF's class-coloured surface, meshed from the voxel blocks.

#include "core/label_set.h"
#include "core/triangle_mesh.h"
#include "fusion/multi_sensor_fuser.h"

namespace semfuse::pipeline {

/// mesh::classColouredTsdfSurface of the fuser's fusedTsdf() and standardDataTerm(), meshed
/// chunk by chunk from the blocks (mesh/chunked_surface.h): the same mesh without ever holding
/// the scene's dense volumes, so it works for scenes of any size.
core::TriangleMesh fusedTsdfSurface(const fusion::MultiSensorFuser& fuser, const core::LabelSet& labels);

}  // namespace semfuse::pipeline
