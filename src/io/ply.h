#pragma once
/// @file Binary little-endian PLY meshes with optional per-vertex RGB colour.

#include "core/triangle_mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace semfuse::io {

/// Writes through a temporary file and a rename; throws core::IoError naming the path.
void writePly(const std::string& path, const core::TriangleMesh& mesh);
/// Reads binary or ASCII PLY with float vertices, optional uchar colours and triangle (or
/// polygon, fan-triangulated) faces. Throws core::IoError naming the file on malformed input.
core::TriangleMesh readPly(const std::string& path);

/// A PLY mesh with an integer object or class id per triangle: the face element's first
/// property among object_id, objectId, instance_id, label, category_id, segment_id, else the
/// vertex element's (Replica and ScanNet write these; a triangle takes the id its vertices
/// share, else its first vertex's). `property` names the one used ("face object_id"), empty
/// with no id (triangle_ids empty then).
struct PlyObjectIds {
  core::TriangleMesh mesh;
  std::string property;
  std::vector<int64_t> triangle_ids;
};
PlyObjectIds readPlyObjectIds(const std::string& path);

}  // namespace semfuse::io
