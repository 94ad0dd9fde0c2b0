#include "pipeline/report.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/palette.h"
#include "io/image_io.h"
#include "io/result_summary.h"
#include "pipeline/result_render.h"
#include "viz/image_views.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace semfuse::pipeline {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A file of the result directory as an href (relative: the page travels with its folder).
std::string href(const std::string& file) {
  std::string out;
  for (unsigned char c : file) {
    if (std::isalnum(c) || c == '.' || c == '_' || c == '-' || c == '+') out += static_cast<char>(c);
    else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

std::string number(const json& v, int digits) {
  if (!v.is_number()) return "–";
  std::ostringstream s;
  s.precision(digits);
  s << std::fixed << v.get<double>();
  return s.str();
}

std::string hexColour(int label, int free_label) {
  const auto c = core::labelColor(label, free_label);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

/// The axis a room is least extended along is taken as up (rooms are wider than high): +z for
/// generated and z-up datasets, −y for camera-convention ones (7-Scenes, TUM: y points down).
Eigen::Vector3d guessUp(const json& grid) {
  const auto dims = grid.at("dims").get<std::vector<int>>();
  const int axis = static_cast<int>(std::min_element(dims.begin(), dims.end()) - dims.begin());
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[axis] = axis == 1 ? -1 : 1;
  return up;
}

/// report_classes.png: an overview of the class meshes with the top third of the room cut away
/// so that the inside shows. Returns false (and the page says so) when there is nothing to draw.
bool renderClasses(const std::string& dir, const json& summary, std::string* why) {
  try {
    RenderView view;
    view.up = guessUp(summary.at("grid"));
    const json& g = summary.at("grid");
    const auto origin = g.at("origin_m").get<std::vector<double>>();
    const auto dims = g.at("dims").get<std::vector<int>>();
    const double voxel = g.at("voxel_size_m").get<double>();
    double lo = 0, hi = 0;
    for (int a = 0; a < 3; ++a) {
      if (view.up[a] == 0) continue;
      const double e0 = origin[a], e1 = origin[a] + voxel * dims[a];
      lo = std::min(e0 * view.up[a], e1 * view.up[a]);
      hi = std::max(e0 * view.up[a], e1 * view.up[a]);
    }
    view.cut_above_m = lo + 0.7 * (hi - lo);
    io::writePng(dir + "/report_classes.png", renderMeshFiles(resultMeshFiles(dir, false), view));
    return true;
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
}

/// report_colour_scale.png: the colour map of the confidence slices, 0 (left) to 1 (right).
void writeColourScale(const std::string& dir) {
  core::DepthImage ramp(256, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 256; ++x) ramp(x, y) = static_cast<float>(x + 1) / 256.f;
  io::writePng(dir + "/report_colour_scale.png", viz::colorizeDepth(ramp, 0.f, 1.f));
}

json readMetrics(const std::string& dir) {
  const std::string path = dir + "/metrics.json";
  if (!fs::exists(path)) return json();
  std::ifstream in(path);
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    throw core::IoError(path, std::string("invalid JSON: ") + e.what());
  }
}

constexpr const char* kStyle = R"(<style>
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 72em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; } td, th { padding: 0.2em 0.7em; text-align: left; }
th { border-bottom: 1px solid #999; } td.n { text-align: right; font-variant-numeric: tabular-nums; }
.swatch { display: inline-block; width: 1em; height: 1em; border: 1px solid #555; vertical-align: middle; }
.render { display: flex; gap: 2em; align-items: flex-start; flex-wrap: wrap; }
img { max-width: 100%; } code { background: #f3f3f3; padding: 0 0.2em; }
.missing { color: #b00; font-weight: bold; }
</style>)";

// Marks every picture that failed to load (a moved or deleted file) visibly in the page, and
// records the count in <body data-images> (the browser test reads it).
constexpr const char* kImageCheck = R"(<script>
window.addEventListener('load', function () {
  var images = document.images, shown = 0;
  for (var i = 0; i < images.length; ++i) {
    if (images[i].complete && images[i].naturalWidth > 0) { ++shown; continue; }
    var note = document.createElement('p');
    note.className = 'missing';
    note.textContent = 'missing picture: ' + images[i].getAttribute('src');
    images[i].parentNode.insertBefore(note, images[i]);
  }
  document.body.setAttribute('data-images', shown + '/' + images.length);
});
</script>)";

void metricsSection(std::ostream& h, const json& metrics) {
  h << "<h2>Metrics</h2>\n";
  if (metrics.is_null()) {
    h << "<p>Not scored yet: <code>semfuse eval --pred DIR --gt DATASET</code> writes metrics.json and "
         "adds them here.</p>\n";
    return;
  }
  h << "<p>Against <code>" << escape(metrics.value("gt", std::string())) << "</code> (docs/metrics.md).</p>\n";
  h << "<table><tr><th>ground truth</th><th>SA</th><th>FA</th><th>TP rate</th><th>distance (voxels)</th>"
       "<th>mIoU</th></tr>\n";
  h << "<tr><td>full</td><td class=n>" << number(metrics.value("sa", json()), 3) << "</td><td class=n>"
    << number(metrics.value("fa", json()), 3) << "</td><td class=n>"
    << number(metrics.value("completion_tp_rate", json()), 3) << "</td><td class=n>"
    << number(metrics.value("surface_distance_vox", json()), 2) << "</td><td class=n>"
    << number(metrics.value("miou", json()), 3) << "</td></tr>\n";
  if (metrics.contains("sa_visible"))
    h << "<tr><td>visible (the paper's protocol)</td><td class=n>" << number(metrics["sa_visible"], 3)
      << "</td><td class=n>" << number(metrics.value("fa_visible", json()), 3) << "</td><td class=n>"
      << number(metrics.value("tp_visible", json()), 3) << "</td><td class=n>"
      << number(metrics.value("dist_visible_vox", json()), 2) << "</td><td class=n>"
      << number(metrics.value("miou_visible", json()), 3) << "</td></tr>\n";
  h << "</table>\n";
  if (metrics.contains("mesh")) {
    const json& m = metrics["mesh"];
    h << "<p>Occupancy surfaces at " << number(m.value("threshold_m", json()), 3) << " m: accuracy "
      << number(m.value("accuracy_m", json()), 4) << " m, completeness " << number(m.value("completeness_m", json()), 4)
      << " m, F-score " << number(m.value("fscore", json()), 3) << ".</p>\n";
  }
  if (metrics.contains("classes")) {
    h << "<table><tr><th>class</th><th>IoU</th><th>ground-truth voxels</th><th>predicted voxels</th></tr>\n";
    for (const auto& c : metrics["classes"])
      h << "<tr><td>" << escape(c.value("class", std::string())) << "</td><td class=n>"
        << number(c.value("iou", json()), 3) << "</td><td class=n>" << c.value("gt_voxels", 0)
        << "</td><td class=n>" << c.value("pred_voxels", 0) << "</td></tr>\n";
    h << "</table>\n";
  }
}

}  // namespace

std::string writeReport(const std::string& dir) {
  const json summary = io::readSummary(dir);
  const core::LabelSet labels = io::summaryLabels(summary, dir);
  const json metrics = readMetrics(dir);
  std::string render_error;
  const bool rendered = renderClasses(dir, summary, &render_error);
  const json confidences = summary.value("confidences", json::array());
  if (!confidences.empty()) writeColourScale(dir);

  const std::string title = summary.contains("model") ? "semfuse reconstruct" : "semfuse fuse";
  const json dataset = summary.value("dataset", json::object());
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=en>\n<head>\n<meta charset=utf-8>\n<title>" << escape(title) << ": "
    << escape(dataset.value("name", std::string())) << "</title>\n"
    << kStyle << "\n" << kImageCheck << "\n</head>\n<body>\n";
  h << "<h1>" << escape(title) << ": " << escape(dataset.value("name", std::string())) << "</h1>\n";
  h << "<table>\n<tr><td>command</td><td><code>" << escape(summary.value("command", std::string())) << "</code></td></tr>\n";
  h << "<tr><td>dataset</td><td><code>" << escape(dataset.value("path", std::string())) << "</code></td></tr>\n";
  if (summary.contains("model")) {
    const json& model = summary["model"];
    const json config = model.value("config", json::object());
    h << "<tr><td>model</td><td><code>" << escape(model.value("path", std::string())) << "</code> ("
      << escape(config.value("fusion", std::string())) << " fusion, " << model.value("parameters", 0)
      << " parameters, trained with seed " << escape(summary.value("seed", json()).dump()) << ")</td></tr>\n";
  }
  if (summary.contains("sensors")) {
    std::string sensors;
    for (const auto& s : summary["sensors"]) {  // names (reconstruct) or records (fuse)
      std::string name = s.is_string() ? s.get<std::string>() : s.value("name", std::string("?"));
      if (s.is_object() && s.contains("frames")) name += " (" + s["frames"].dump() + " frames)";
      sensors += (sensors.empty() ? "" : ", ") + name;
    }
    h << "<tr><td>sensors</td><td>" << escape(sensors) << ", every " << summary.value("frame_step", 1)
      << ". frame</td></tr>\n";
  }
  const json& grid = summary.at("grid");
  const auto dims = grid.at("dims").get<std::vector<int>>();
  h << "<tr><td>grid</td><td>" << dims[0] << " × " << dims[1] << " × " << dims[2] << " voxels of "
    << number(grid.at("voxel_size_m"), 3) << " m</td></tr>\n";
  if (summary.contains("timings_s"))
    h << "<tr><td>time</td><td>" << number(summary["timings_s"].value("total", json()), 1) << " s</td></tr>\n";
  h << "<tr><td>version</td><td>" << escape(summary.value("semfuse_version", std::string())) << "</td></tr>\n</table>\n";

  h << "<h2>Labelled scene</h2>\n<div class=render>\n";
  if (rendered)
    h << "<img src=report_classes.png width=960 height=720 alt='class meshes, top of the room cut away'>\n";
  else
    h << "<p>No picture: " << escape(render_error) << "</p>\n";
  const json counts = summary.value("label_counts", json::object());
  h << "<table><tr><th></th><th>class</th><th>voxels</th></tr>\n";
  for (int l = 0; l < labels.numLabels(); ++l) {
    const std::string name = labels.name(l);
    h << "<tr><td><span class=swatch style='background:" << hexColour(l, labels.freeLabel()) << "'></span></td><td>"
      << escape(name) << "</td><td class=n>" << (counts.contains(name) ? counts[name].dump() : "–") << "</td></tr>\n";
  }
  h << "</table>\n</div>\n";

  metricsSection(h, metrics);

  if (!confidences.empty()) {
    h << "<h2>Confidences</h2>\n<p>Horizontal slices at 20, 40 and 60 % of the height (top view, +y up), "
         "black where the sensor saw nothing; each sensor's colours span 0 to its maximum:</p>\n"
         "<p><img src=report_colour_scale.png width=256 height=16 alt='colour scale'> 0 … max</p>\n";
    for (const auto& c : confidences) {
      const std::string file = c.value("slices", std::string());
      h << "<h3>" << escape(c.value("sensor", std::string())) << "</h3>\n<p>mean over observed voxels "
        << number(c.value("mean_observed", json()), 3) << ", max " << number(c.value("max", json()), 3) << "</p>\n"
        << "<img src='" << href(file) << "' alt='confidence slices of " << escape(c.value("sensor", std::string()))
        << "'>\n";
    }
  }

  h << "<h2>Files</h2>\n<table><tr><th>file</th><th>class</th><th>vertices</th><th>triangles</th><th>watertight</th></tr>\n";
  for (const auto& m : summary.value("meshes", json::array())) {
    const std::string file = m.value("file", std::string());
    h << "<tr><td><a href='" << href(file) << "'>" << escape(file) << "</a></td><td>" << escape(m.value("label", std::string()))
      << "</td><td class=n>" << m.value("vertices", 0) << "</td><td class=n>" << m.value("triangles", 0)
      << "</td><td>" << (m.value("watertight", false) ? "yes" : "no") << "</td></tr>\n";
  }
  for (const char* file : {"volumes.npz", "summary.json", "metrics.json"})
    if (fs::exists(dir + "/" + file)) h << "<tr><td><a href='" << file << "'>" << file << "</a></td></tr>\n";
  h << "</table>\n<p>Volumes: docs/outputs.md (arrays [z, y, x(, label)]).</p>\n</body>\n</html>\n";

  const std::string path = dir + "/index.html";
  core::writeTextFile(path, h.str());
  return path;
}

}  // namespace semfuse::pipeline
