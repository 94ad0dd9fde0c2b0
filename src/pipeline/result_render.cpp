#include "pipeline/result_render.h"

#include "io/ply.h"
#include "io/result_summary.h"
#include "viz/mesh_renderer.h"

#include <cmath>
#include <stdexcept>

namespace semfuse::pipeline {

namespace {

/// Drops triangles reaching above `height` along `up`.
void cutAbove(core::TriangleMesh& m, const Eigen::Vector3d& up, double height) {
  std::vector<Eigen::Vector3i> kept;
  for (const auto& t : m.triangles) {
    bool above = false;
    for (int k = 0; k < 3; ++k) above |= m.vertices[t[k]].cast<double>().dot(up) > height;
    if (!above) kept.push_back(t);
  }
  m.triangles = std::move(kept);
}

}  // namespace

Eigen::Vector3d parseUpAxis(const std::string& s) {
  const bool neg = !s.empty() && s[0] == '-';
  const char axis = s.empty() ? '?' : s.back();
  if (s.size() > 2 || (s.size() == 2 && !neg) || (axis != 'x' && axis != 'y' && axis != 'z'))
    throw std::invalid_argument("--up must be one of x, y, z, -x, -y, -z, got '" + s + "'");
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis - 'x'] = neg ? -1 : 1;
  return up;
}

std::vector<std::string> resultMeshFiles(const std::string& dir, bool tsdf) {
  const nlohmann::json summary = io::readSummary(dir);  // (not inline: the loop would iterate a dead temporary)
  std::vector<std::string> files;
  for (const auto& m : summary.at("meshes")) {
    const bool is_tsdf = m.at("label") == "tsdf";
    if (tsdf == is_tsdf) files.push_back(dir + "/" + m.at("file").get<std::string>());
  }
  return files;
}

core::ColorImage renderMeshFiles(const std::vector<std::string>& files, const RenderView& view) {
  if (files.empty()) throw std::invalid_argument("nothing to render: no meshes");
  std::vector<core::TriangleMesh> meshes;
  for (const auto& f : files) meshes.push_back(io::readPly(f));
  if (std::isfinite(view.cut_above_m))
    for (auto& m : meshes) cutAbove(m, view.up, view.cut_above_m);
  std::vector<const core::TriangleMesh*> visible;
  for (const auto& m : meshes)
    if (!m.vertices.empty() && !m.triangles.empty()) visible.push_back(&m);
  if (visible.empty()) throw std::invalid_argument("nothing to render: all meshes are empty");
  core::PinholeIntrinsics K;
  K.width = view.width;
  K.height = view.height;
  K.fx = K.fy = 0.9 * view.width;
  K.cx = (view.width - 1) / 2.0;
  K.cy = (view.height - 1) / 2.0;
  if (view.eye.size() != view.target.size() || (!view.eye.empty() && view.eye.size() != 3))
    throw std::invalid_argument("--eye and --target take x,y,z each and go together");
  core::RigidTransform camera;
  if (!view.eye.empty()) {
    camera = viz::lookAtCamera({view.eye[0], view.eye[1], view.eye[2]},
                               {view.target[0], view.target[1], view.target[2]}, view.up);
  } else {
    const auto [lo, hi] = viz::meshBounds(visible);
    camera = viz::overviewCamera(lo, hi, view.up, K, view.azimuth_deg, view.elevation_deg);
  }
  return viz::renderMeshes(visible, K, camera);
}

}  // namespace semfuse::pipeline
