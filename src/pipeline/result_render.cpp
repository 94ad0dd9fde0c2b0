#include "pipeline/result_render.h"

#include "pipeline/result_files.h"

#include "core/palette.h"
#include "io/image_io.h"
#include "io/ply.h"
#include "eval/grid_alignment.h"
#include "io/result_volumes.h"
#include "mesh/class_surfaces.h"
#include "mesh/marching_cubes.h"
#include "io/result_summary.h"
#include "viz/mesh_renderer.h"

#include <algorithm>
#include <cmath>
#include <optional>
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

namespace {

core::PinholeIntrinsics viewIntrinsics(const RenderView& view) {
  core::PinholeIntrinsics K;
  K.width = view.width;
  K.height = view.height;
  K.fx = K.fy = 0.9 * view.width;
  K.cx = (view.width - 1) / 2.0;
  K.cy = (view.height - 1) / 2.0;
  return K;
}

/// The meshes with `view`'s cut applied, empty ones left out.
std::vector<const core::TriangleMesh*> prepare(std::vector<core::TriangleMesh>& meshes, const RenderView& view) {
  if (std::isfinite(view.cut_above_m))
    for (auto& m : meshes) cutAbove(m, view.up, view.cut_above_m);
  std::vector<const core::TriangleMesh*> kept;
  for (const auto& m : meshes)
    if (!m.vertices.empty() && !m.triangles.empty()) kept.push_back(&m);
  return kept;
}

/// `view`'s camera: its eye and target, or the overview of `framing`'s bounds.
core::RigidTransform viewCamera(const RenderView& view, const std::vector<const core::TriangleMesh*>& framing,
                                const core::PinholeIntrinsics& K) {
  if (view.eye.size() != view.target.size() || (!view.eye.empty() && view.eye.size() != 3))
    throw std::invalid_argument("--eye and --target take x,y,z each and go together");
  if (!view.eye.empty())
    return viz::lookAtCamera({view.eye[0], view.eye[1], view.eye[2]}, {view.target[0], view.target[1], view.target[2]},
                             view.up);
  if (framing.empty()) throw std::invalid_argument("nothing to render: all meshes are empty");
  const auto [lo, hi] = viz::meshBounds(framing);
  return viz::overviewCamera(lo, hi, view.up, K, view.azimuth_deg, view.elevation_deg);
}

void fill(core::ColorImage& image, int x0, int y0, int w, int h, const std::array<uint8_t, 3>& c) {
  for (int y = std::max(0, y0); y < std::min(image.height(), y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(image.width(), x0 + w); ++x)
      for (int k = 0; k < 3; ++k) image(x, y, k) = c[static_cast<size_t>(k)];
}

}  // namespace

core::ColorImage renderMeshFiles(const std::vector<std::string>& files, const RenderView& view) {
  if (files.empty()) throw std::invalid_argument("nothing to render: no meshes");
  std::vector<core::TriangleMesh> meshes = readMeshFiles(files);
  const std::vector<const core::TriangleMesh*> visible = prepare(meshes, view);
  if (visible.empty()) throw std::invalid_argument("nothing to render: all meshes are empty");
  const core::PinholeIntrinsics K = viewIntrinsics(view);
  return viz::renderMeshes(visible, K, viewCamera(view, visible, K));
}

FigurePanel resultPanel(const std::string& dir, const std::string& title) {
  FigurePanel p{title, {}};
  p.meshes = readMeshFiles(resultMeshFiles(dir, false));
  return p;
}

FigurePanel groundTruthPanel(const core::Dataset& dataset, bool visible, const std::string& title) {
  if (!dataset.ground_truth)
    throw std::invalid_argument("dataset '" + dataset.root + "' has no ground truth label volume");
  std::optional<core::LabelVolume> gt = visible ? dataset.visibleGroundTruth() : dataset.ground_truth;
  if (!gt) throw std::invalid_argument("dataset '" + dataset.root + "' has no visibility mask of its ground truth");
  FigurePanel p{title, {}};
  for (auto& s : mesh::labelClassSurfaces(*gt, dataset.labels)) p.meshes.push_back(std::move(s.mesh));
  return p;
}

std::vector<LegendEntry> classLegend(const core::LabelSet& labels) {
  std::vector<LegendEntry> legend;
  for (int l = 0; l < labels.freeLabel(); ++l) legend.push_back({labels.name(l), core::labelColor(l, labels.freeLabel())});
  return legend;
}

std::vector<LegendEntry> errorLegend() {
  return {{"right class", {60, 170, 75}},
          {"wrong class", {220, 50, 40}},
          {"missed (free or unobserved)", {245, 170, 40}},
          {"false (free in the ground truth)", {70, 70, 70}}};
}

FigurePanel errorPanel(const std::string& dir, const core::Dataset& dataset, bool visible, const std::string& title) {
  if (!dataset.ground_truth)
    throw std::invalid_argument("dataset '" + dataset.root + "' has no ground truth label volume");
  const std::optional<core::LabelVolume> gt = visible ? dataset.visibleGroundTruth() : dataset.ground_truth;
  if (!gt) throw std::invalid_argument("dataset '" + dataset.root + "' has no visibility mask of its ground truth");
  const io::ResultVolumes result = io::readResultVolumes(dir + "/volumes.npz");
  const std::vector<uint8_t> pred =
      eval::resampleToGrid(result.labels().labels, result.grid, gt->grid, core::kUnknownLabel);
  const int free_label = dataset.labels.freeLabel();
  enum Outcome : uint8_t { kRight, kWrong, kMissed, kFalse, kNone };
  core::LabelVolume outcome(gt->grid);
  for (size_t v = 0; v < pred.size(); ++v) {
    const int g = gt->labels[v], p = pred[v];
    const bool g_occupied = g < free_label, p_occupied = p < free_label;
    outcome.labels[v] = g_occupied ? (p == g ? kRight : p_occupied ? kWrong : kMissed)
                                   : (g == free_label && p_occupied ? kFalse : kNone);
  }
  const std::vector<LegendEntry> legend = errorLegend();
  FigurePanel panel{title, {}};
  for (int o = kRight; o <= kFalse; ++o) {
    core::TriangleMesh m = mesh::labelSurface(outcome, o);
    m.vertex_colors.assign(m.vertices.size(), legend[static_cast<size_t>(o)].colour);
    panel.meshes.push_back(std::move(m));
  }
  return panel;
}

core::ColorImage comparisonFigure(const std::vector<FigurePanel>& panels, const std::vector<LegendEntry>& legend,
                                  const RenderView& view, int columns) {
  if (panels.empty()) throw std::invalid_argument("comparisonFigure: no panels");
  columns = std::clamp(columns, 1, static_cast<int>(panels.size()));
  const core::PinholeIntrinsics K = viewIntrinsics(view);
  std::vector<std::vector<core::TriangleMesh>> meshes;
  for (const auto& p : panels) meshes.push_back(p.meshes);
  std::vector<std::vector<const core::TriangleMesh*>> shown;
  for (auto& m : meshes) shown.push_back(prepare(m, view));
  const core::RigidTransform camera = viewCamera(view, shown.front(), K);

  const int title_h = std::max(24, view.height / 18), gap = 8;
  const double text_h = 0.55 * title_h;
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  const int width = columns * view.width + (columns - 1) * gap;
  // The legend: one swatch and name per class, wrapped to the figure's width.
  std::vector<std::pair<int, int>> legend_at;  // per class: (x, row)
  int x = 0, legend_rows = 1;
  for (const LegendEntry& entry : legend) {
    const int w = title_h + io::textWidth(entry.name, text_h) + title_h;
    if (x + w > width && x > 0) x = 0, ++legend_rows;
    legend_at.push_back({x, legend_rows - 1});
    x += w;
  }
  const int panels_h = rows * (title_h + view.height) + (rows - 1) * gap;
  core::ColorImage figure(width, panels_h + gap + legend_rows * title_h, 3, 255);
  const std::array<uint8_t, 3> ink{20, 20, 20};
  for (size_t i = 0; i < panels.size(); ++i) {
    const int px = static_cast<int>(i) % columns * (view.width + gap);
    const int py = static_cast<int>(i) / columns * (title_h + view.height + gap);
    const int tw = io::textWidth(panels[i].title, text_h);
    io::drawText(figure, panels[i].title, px + (view.width - tw) / 2, py + title_h - title_h / 4, text_h, ink);
    if (shown[i].empty()) continue;  // nothing to draw: a blank panel under its title
    const core::ColorImage image = viz::renderMeshes(shown[i], K, camera);
    for (int v = 0; v < view.height; ++v)
      std::copy_n(image.row(v), 3 * view.width, figure.row(py + title_h + v) + 3 * px);
  }
  for (size_t e = 0; e < legend.size(); ++e) {
    const auto [lx, row] = legend_at[e];
    const int ly = panels_h + gap + row * title_h;
    fill(figure, lx + title_h / 4, ly + title_h / 4, title_h / 2, title_h / 2, legend[e].colour);
    io::drawText(figure, legend[e].name, lx + title_h, ly + title_h - title_h / 4, text_h, ink);
  }
  return figure;
}

}  // namespace semfuse::pipeline
