#pragma once
/// @file Meshes of a result directory and their records in summary.json.

#include "core/label_set.h"
#include "core/triangle_mesh.h"
#include "mesh/class_surfaces.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace semfuse::pipeline {

/// Class name made safe for a file name ("tvs", "my_class").
std::string fileSafe(const std::string& name);

/// Writes `mesh` as dir/file (PLY) and returns its record {file, label, vertices, triangles,
/// watertight}.
nlohmann::json writeMeshFile(const std::string& dir, const std::string& file,
                             const std::string& label, const core::TriangleMesh& mesh);

/// Writes each surface as dir/mesh_<class>.ply; returns their records, in order.
nlohmann::json writeClassMeshes(const std::string& dir, const std::vector<mesh::ClassSurface>& surfaces,
                                const core::LabelSet& labels);

/// The meshes of the PLY files, in order, read one file per thread (the report reads a dozen
/// back); throws the first file's error.
std::vector<core::TriangleMesh> readMeshFiles(const std::vector<std::string>& files);

}  // namespace semfuse::pipeline
