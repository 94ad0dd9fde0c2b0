#include "pipeline/result_files.h"

#include "io/ply.h"
#include "mesh/topology.h"

#include <cctype>

namespace semfuse::pipeline {

std::string fileSafe(const std::string& name) {
  std::string out;
  for (char c : name) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out.empty() ? "class" : out;
}

nlohmann::json writeMeshFile(const std::string& dir, const std::string& file,
                             const std::string& label, const core::TriangleMesh& mesh) {
  io::writePly(dir + "/" + file, mesh);
  return {{"file", file}, {"label", label}, {"vertices", mesh.vertices.size()},
          {"triangles", mesh.triangles.size()}, {"watertight", mesh::isWatertight(mesh)}};
}

nlohmann::json writeClassMeshes(const std::string& dir, const std::vector<mesh::ClassSurface>& surfaces,
                                const core::LabelSet& labels) {
  nlohmann::json records = nlohmann::json::array();
  for (const auto& s : surfaces) {
    const std::string& name = labels.classes.at(static_cast<size_t>(s.label));
    records.push_back(writeMeshFile(dir, "mesh_" + fileSafe(name) + ".ply", name, s.mesh));
  }
  return records;
}

}  // namespace semfuse::pipeline
