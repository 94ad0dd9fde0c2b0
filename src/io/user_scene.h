#pragma once
/// @file The files of a user's own scene for `semfuse simulate --mesh` (docs/simulator.md):
/// a mesh split into named objects, the map from object names to classes, and camera poses.

#include "core/class_map.h"
#include "core/labelled_mesh.h"
#include "core/pose.h"

#include <string>
#include <vector>

namespace semfuse::io {

/// OBJ (by tinyobjloader; objects `o` and groups `g` name the objects, faces before any name
/// belong to the file's stem; polygons triangulated) or PLY (objects named by the decimal
/// value of an id property, see readPlyObjectIds; without one, the whole mesh is one object
/// named after the file's stem), by extension. Throws core::IoError naming the file.
core::LabelledMesh readLabelledMesh(const std::string& path);

/// A JSON map {"classes": [...], "rules": [{"pattern": "chair*", "class": "chair"}, ...],
/// "default": "objects"}; "classes" defaults to SSCNet's 11, "default" to none (unmatched
/// objects are an error). Throws core::IoError naming the file for malformed JSON or a map
/// that ClassMap::validate rejects.
core::ClassMap readClassMap(const std::string& path);

/// Camera-to-world poses, one per line as 16 (4×4) or 12 (3×4) row-major numbers; blank lines
/// and lines starting with '#' are skipped. Camera frame x right, y down, z forward (OpenCV).
/// Throws core::IoError naming the file and line for a garbled line, a non-rigid matrix or no
/// pose at all.
std::vector<core::RigidTransform> readPoseList(const std::string& path);

}  // namespace semfuse::io
