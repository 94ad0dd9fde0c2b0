#include "pipeline/result_files.h"

#include "io/ply.h"
#include "mesh/topology.h"

#include <cctype>
#include <exception>
#include <vector>

namespace semfuse::pipeline {

namespace {

/// Calls work(i) for i in [0, n), one file per thread; rethrows the first failure in index
/// order once all have run.
template <typename Work>
void forEachFile(size_t n, Work&& work) {
  std::vector<std::exception_ptr> failures(n);
#pragma omp parallel for schedule(dynamic, 1)
  for (int64_t i = 0; i < static_cast<int64_t>(n); ++i) {
    try {
      work(size_t(i));
    } catch (...) {
      failures[size_t(i)] = std::current_exception();
    }
  }
  for (const std::exception_ptr& f : failures)
    if (f) std::rethrow_exception(f);
}

}  // namespace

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
  // One class per thread: each has its own file, and the topology check and PLY encoding of
  // a dozen meshes ran on one core.
  std::vector<nlohmann::json> records(surfaces.size());
  forEachFile(surfaces.size(), [&](size_t i) {
    const mesh::ClassSurface& s = surfaces[i];
    const std::string& name = labels.classes.at(static_cast<size_t>(s.label));
    records[i] = writeMeshFile(dir, "mesh_" + fileSafe(name) + ".ply", name, s.mesh);
  });
  return nlohmann::json(records);
}

std::vector<core::TriangleMesh> readMeshFiles(const std::vector<std::string>& files) {
  std::vector<core::TriangleMesh> meshes(files.size());
  forEachFile(files.size(), [&](size_t i) { meshes[i] = io::readPly(files[i]); });
  return meshes;
}

}  // namespace semfuse::pipeline
