#pragma once
/// @file Pictures of a result directory's meshes (what `semfuse render` and the HTML report show).

#include "core/dataset.h"
#include "core/image.h"
#include "core/label_set.h"
#include "core/triangle_mesh.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace semfuse::pipeline {

/// Where the camera looks from.
struct RenderView {
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();  ///< the world's up direction (unit axis)
  int width = 960, height = 720;
  double azimuth_deg = 35, elevation_deg = 55;  ///< the overview's angles around `up`
  /// A camera at `eye` looking at `target` (world metres) instead of the overview; both or none.
  std::vector<double> eye, target;
  /// Triangles reaching above this height along `up` are dropped (to look into a room).
  double cut_above_m = std::numeric_limits<double>::infinity();
};

/// "x", "y", "z", "-x", "-y", "-z" as a unit vector; throws std::invalid_argument otherwise.
Eigen::Vector3d parseUpAxis(const std::string& axis);

/// The mesh files summary.json of result directory `dir` lists: the per-class meshes, or with
/// `tsdf` the TSDF surface (semfuse fuse). Throws core::IoError for a missing summary.
std::vector<std::string> resultMeshFiles(const std::string& dir, bool tsdf);

/// Renders PLY files (vertex colours) seen as `view` says. Throws std::invalid_argument when
/// there is nothing to render and core::IoError for an unreadable file.
core::ColorImage renderMeshFiles(const std::vector<std::string>& files, const RenderView& view);

/// One picture of a comparison figure: a title over the meshes it shows.
struct FigurePanel {
  std::string title;
  std::vector<core::TriangleMesh> meshes;
};
/// The class meshes of result directory `dir`.
FigurePanel resultPanel(const std::string& dir, const std::string& title);
/// The class surfaces of the dataset's ground truth; with `visible`, only its voxels a dense
/// perfect trajectory sees (the paper's protocol). Throws std::invalid_argument when the
/// dataset has no ground truth (or no visibility mask).
FigurePanel groundTruthPanel(const core::Dataset& dataset, bool visible, const std::string& title);
/// Where result `dir` is right and wrong about the ground truth (visible: the paper's
/// protocol), as surfaces of the voxels of each outcome on the ground truth's grid: right class,
/// wrong class, missed (an occupied voxel labelled free or left unobserved), false (a free
/// voxel labelled occupied). Their colours are errorLegend()'s.
FigurePanel errorPanel(const std::string& dir, const core::Dataset& dataset, bool visible, const std::string& title);

/// A legend entry: a colour swatch and its name.
struct LegendEntry {
  std::string name;
  std::array<uint8_t, 3> colour;
};
/// Every class of `labels` in its palette colour (free space left out).
std::vector<LegendEntry> classLegend(const core::LabelSet& labels);
/// The outcomes of errorPanel.
std::vector<LegendEntry> errorLegend();

/// The panels side by side (`columns` per row), all from one camera — `view`'s, framed on the
/// first panel (the ground truth when there is one) — each under its title, with the legend
/// below.
core::ColorImage comparisonFigure(const std::vector<FigurePanel>& panels, const std::vector<LegendEntry>& legend,
                                  const RenderView& view, int columns);

}  // namespace semfuse::pipeline
