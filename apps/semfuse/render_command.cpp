// `semfuse render`: a picture of the meshes of a result directory (or of given PLY files).
#include "commands.h"

#include "io/image_io.h"
#include "io/ply.h"
#include "io/result_summary.h"
#include "viz/mesh_renderer.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <cmath>
#include <limits>
#include <memory>

namespace semfuse::cli {

namespace {

struct RenderArgs {
  std::string input;
  std::vector<std::string> meshes;
  std::string what = "classes";
  std::string out;
  std::string up = "z";
  int width = 960, height = 720;
  double azimuth_deg = 35, elevation_deg = 55;
  std::vector<double> eye, target;
  double cut_above_m = std::numeric_limits<double>::infinity();
};

/// Drops triangles reaching above `height` along `up` (to look into a room from above).
void cutAbove(core::TriangleMesh& m, const Eigen::Vector3d& up, double height) {
  std::vector<Eigen::Vector3i> kept;
  for (const auto& t : m.triangles) {
    bool above = false;
    for (int k = 0; k < 3; ++k) above |= m.vertices[t[k]].cast<double>().dot(up) > height;
    if (!above) kept.push_back(t);
  }
  m.triangles = std::move(kept);
}

Eigen::Vector3d parseUp(const std::string& s) {
  const bool neg = !s.empty() && s[0] == '-';
  const char axis = s.empty() ? '?' : s.back();
  if (s.size() > 2 || (s.size() == 2 && !neg) || (axis != 'x' && axis != 'y' && axis != 'z'))
    throw std::invalid_argument("--up must be one of x, y, z, -x, -y, -z, got '" + s + "'");
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis - 'x'] = neg ? -1 : 1;
  return up;
}

void runRender(const RenderArgs& a) {
  namespace fs = std::filesystem;
  std::vector<std::string> files = a.meshes;
  if (!a.input.empty()) {
    const nlohmann::json summary = io::readSummary(a.input);
    for (const auto& m : summary.at("meshes")) {
      const bool is_tsdf = m.at("label") == "tsdf";
      if ((a.what == "tsdf") == is_tsdf) files.push_back(a.input + "/" + m.at("file").get<std::string>());
    }
  }
  if (files.empty()) throw std::invalid_argument("nothing to render: give --input or --mesh");
  std::vector<core::TriangleMesh> meshes;
  for (const auto& f : files) meshes.push_back(io::readPly(f));
  if (std::isfinite(a.cut_above_m))
    for (auto& m : meshes) cutAbove(m, parseUp(a.up), a.cut_above_m);
  std::vector<const core::TriangleMesh*> ptrs;
  for (const auto& m : meshes)
    if (!m.vertices.empty()) ptrs.push_back(&m);
  if (ptrs.empty()) throw std::invalid_argument("all meshes are empty");
  core::PinholeIntrinsics K;
  K.width = a.width;
  K.height = a.height;
  K.fx = K.fy = 0.9 * a.width;
  K.cx = (a.width - 1) / 2.0;
  K.cy = (a.height - 1) / 2.0;
  if (a.eye.size() != a.target.size() || (a.eye.size() != 0 && a.eye.size() != 3))
    throw std::invalid_argument("--eye and --target take x,y,z each and go together");
  const Eigen::Vector3d up = parseUp(a.up);
  core::RigidTransform cam;
  if (!a.eye.empty()) {
    cam = viz::lookAtCamera({a.eye[0], a.eye[1], a.eye[2]}, {a.target[0], a.target[1], a.target[2]}, up);
  } else {
    const auto [lo, hi] = viz::meshBounds(ptrs);
    cam = viz::overviewCamera(lo, hi, up, K, a.azimuth_deg, a.elevation_deg);
  }
  io::writePng(a.out, viz::renderMeshes(ptrs, K, cam));
}

}  // namespace

void registerRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand("render", "Render the meshes of a result (or PLY files) to a PNG");
  cmd->footer(R"(Examples:
  semfuse render --input out/room --out room.png                 # per-class meshes, z up
  semfuse render --input out/7scenes --what tsdf --up -y --out 7scenes.png
  semfuse render --mesh a.ply --mesh b.ply --azimuth 120 --out ab.png
  semfuse render --mesh sim/scene_0000/scene.ply --cut-above 2.3 --out layout3d.png)");
  cmd->add_option("--input,-i", args->input, "Result directory of fuse (reads its summary.json)");
  cmd->add_option("--mesh", args->meshes, "PLY file (repeatable)");
  cmd->add_option("--what", args->what, "Which meshes of --input: classes or tsdf")
      ->check(CLI::IsMember({"classes", "tsdf"}))->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Output PNG")->required();
  cmd->add_option("--up", args->up, "World up axis: x, y, z, -x, -y, -z")->capture_default_str();
  cmd->add_option("--width", args->width, "Image width")->check(CLI::Range(16, 8192))->capture_default_str();
  cmd->add_option("--height", args->height, "Image height")->check(CLI::Range(16, 8192))->capture_default_str();
  cmd->add_option("--azimuth", args->azimuth_deg, "View azimuth around up (degrees)")->capture_default_str();
  cmd->add_option("--elevation", args->elevation_deg, "View elevation (degrees)")->capture_default_str();
  cmd->add_option("--eye", args->eye, "Camera position x,y,z (world metres) instead of the overview")
      ->delimiter(',');
  cmd->add_option("--cut-above", args->cut_above_m,
                  "Drop triangles higher than this along --up (m), e.g. to remove a ceiling");
  cmd->add_option("--target", args->target, "Point the camera looks at, x,y,z")->delimiter(',');
  cmd->callback([args] { runRender(*args); });
}

}  // namespace semfuse::cli
