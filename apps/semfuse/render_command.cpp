// `semfuse render`: a picture of the meshes of a result directory (or of given PLY files).
#include "commands.h"

#include "dataset_arg.h"
#include "io/image_io.h"
#include "io/result_summary.h"
#include "pipeline/result_render.h"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <memory>
#include <optional>

namespace semfuse::cli {

namespace {

struct RenderArgs {
  std::vector<std::string> inputs;
  std::vector<std::string> meshes;
  std::string what = "classes";
  std::string gt;
  bool visible = false;
  bool errors = false;
  std::vector<std::string> titles;
  int columns = 0;
  std::string out;
  std::string up = "z";
  pipeline::RenderView view;
};

/// Several results (and/or the ground truth) side by side from one camera, with the legend.
void renderComparison(const RenderArgs& a) {
  if (!a.meshes.empty()) throw std::invalid_argument("--mesh cannot be combined with a comparison (--gt or several --input)");
  if (a.what != "classes") throw std::invalid_argument("a comparison shows class meshes (--what classes)");
  std::vector<pipeline::FigurePanel> panels;
  auto title = [&](const std::string& fallback) {
    return panels.size() < a.titles.size() ? a.titles[panels.size()] : fallback;
  };
  std::optional<core::LabelSet> labels;
  std::optional<core::Dataset> ds;
  if (!a.gt.empty()) {
    ds = openDatasetArg(a.gt, "auto");
    panels.push_back(pipeline::groundTruthPanel(*ds, a.visible, title(a.visible ? "ground truth (visible)" : "ground truth")));
    labels = ds->labels;
  } else if (a.errors) {
    throw std::invalid_argument("--errors needs the ground truth (--gt)");
  }
  for (const auto& dir : a.inputs) {
    const core::LabelSet l = io::summaryLabels(io::readSummary(dir), dir);
    if (labels && l != *labels) throw std::invalid_argument("'" + dir + "' has other classes than the first panel");
    labels = l;
    const std::string name = title(std::filesystem::path(dir).filename().string());
    panels.push_back(a.errors ? pipeline::errorPanel(dir, *ds, a.visible, name) : pipeline::resultPanel(dir, name));
  }
  if (a.titles.size() > panels.size())
    throw std::invalid_argument(std::to_string(a.titles.size()) + " titles for " + std::to_string(panels.size()) + " panels");
  std::vector<pipeline::LegendEntry> legend = pipeline::classLegend(*labels);
  if (a.errors)
    for (const auto& e : pipeline::errorLegend()) legend.push_back(e);
  io::writePng(a.out, pipeline::comparisonFigure(panels, legend, a.view,
                                                 a.columns > 0 ? a.columns : static_cast<int>(panels.size())));
}

void runRender(RenderArgs a) {
  a.view.up = pipeline::parseUpAxis(a.up);
  if (!a.gt.empty() || a.inputs.size() > 1) return renderComparison(a);
  if (a.visible || a.errors || !a.titles.empty() || a.columns > 0)
    throw std::invalid_argument("--visible, --errors, --title and --columns belong to a comparison (--gt or several --input)");
  std::vector<std::string> files = a.meshes;
  for (const auto& dir : a.inputs)
    for (const auto& f : pipeline::resultMeshFiles(dir, a.what == "tsdf")) files.push_back(f);
  if (files.empty()) throw std::invalid_argument("nothing to render: give --input or --mesh");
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
  semfuse render --mesh sim/scene_0000/scene.ply --cut-above 2.3 --out layout3d.png
  semfuse render --gt test/scene_0003 --input out/t3-standard --input out/t3-learned \
      --title "ground truth" --title standard --title learned --cut-above 1.8 --out t3.png

  semfuse render --gt test/scene_0003 --visible --errors --input out/t3-standard --input out/t3-learned \
      --cut-above 1.8 --out t3-errors.png

A comparison (--gt or several --input) renders every panel from the same camera, framed on the
first panel, with the class legend below; --errors shows each result's voxels by outcome
against the ground truth (its grid) beside the ground truth itself.)");
  cmd->add_option("--input,-i", args->inputs,
                  "Result directory of fuse or reconstruct (reads its summary.json); several: side by side");
  cmd->add_option("--gt", args->gt, "Dataset whose ground truth is the first panel of a comparison");
  cmd->add_flag("--visible", args->visible, "With --gt: only the ground truth a dense perfect trajectory sees");
  cmd->add_flag("--errors", args->errors,
                "With --gt: each result as its errors against the ground truth (right class, wrong class, "
                "missed, false)");
  cmd->add_option("--title", args->titles, "Panel titles in order (ground truth first; default: directory names)");
  cmd->add_option("--columns", args->columns, "Panels per row of a comparison (default: all in one row)")
      ->check(CLI::NonNegativeNumber);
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
