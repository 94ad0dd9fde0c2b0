#pragma once
/// @file A user's scene mesh split into named objects (OBJ objects and groups, PLY id
/// properties): what `semfuse simulate --mesh` renders and labels.

#include "core/triangle_mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace semfuse::core {

struct LabelledMesh {
  TriangleMesh mesh;                      ///< world metres, in the file's own axes
  std::vector<std::string> object_names;  ///< distinct, in order of first appearance
  std::vector<uint32_t> triangle_object;  ///< per triangle, an index into object_names
};

}  // namespace semfuse::core
