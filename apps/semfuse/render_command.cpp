// `semfuse render`: a picture of the meshes of a result directory (or of given PLY files).
#include "commands.h"

#include "io/image_io.h"
#include "pipeline/result_render.h"

#include <CLI/CLI.hpp>

#include <memory>

namespace semfuse::cli {

namespace {

struct RenderArgs {
  std::string input;
  std::vector<std::string> meshes;
  std::string what = "classes";
  std::string out;
  std::string up = "z";
  pipeline::RenderView view;
};

void runRender(RenderArgs a) {
  std::vector<std::string> files = a.meshes;
  if (!a.input.empty())
    for (const auto& f : pipeline::resultMeshFiles(a.input, a.what == "tsdf")) files.push_back(f);
  if (files.empty()) throw std::invalid_argument("nothing to render: give --input or --mesh");
  a.view.up = pipeline::parseUpAxis(a.up);
  io::writePng(a.out, pipeline::renderMeshFiles(files, a.view));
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
  cmd->add_option("--width", args->view.width, "Image width")->check(CLI::Range(16, 8192))->capture_default_str();
  cmd->add_option("--height", args->view.height, "Image height")->check(CLI::Range(16, 8192))->capture_default_str();
  cmd->add_option("--azimuth", args->view.azimuth_deg, "View azimuth around up (degrees)")->capture_default_str();
  cmd->add_option("--elevation", args->view.elevation_deg, "View elevation (degrees)")->capture_default_str();
  cmd->add_option("--eye", args->view.eye, "Camera position x,y,z (world metres) instead of the overview")
      ->delimiter(',');
  cmd->add_option("--cut-above", args->view.cut_above_m,
                  "Drop triangles higher than this along --up (m), e.g. to remove a ceiling");
  cmd->add_option("--target", args->view.target, "Point the camera looks at, x,y,z")->delimiter(',');
  cmd->callback([args] { runRender(*args); });
}

}  // namespace semfuse::cli
