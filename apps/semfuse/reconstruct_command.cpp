// `semfuse reconstruct`: fuse a dataset and run a trained model on the whole scene: labels,
// class probabilities, per-class meshes, per-sensor confidences (docs/outputs.md).
#include "commands.h"
#include "dataset_arg.h"
#include "fusion_outputs.h"
#include "progress.h"

#include "core/error.h"
#include "core/palette.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/npz.h"
#include "io/ply.h"
#include "mesh/marching_cubes.h"
#include "mesh/topology.h"
#include "nn/reconstruction_model.h"
#include "viz/image_views.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

namespace semfuse::cli {

namespace {

struct ReconstructArgs {
  std::string dataset = "builtin:room";
  std::string format = "auto";
  std::string model = SEMFUSE_DEFAULT_MODEL;
  std::string out;
  std::vector<std::string> sensors;
  double voxel_size_m = 0;
  int tile = 0;
  int margin = nn::kDefaultTileMargin;
  int threads = 0;
  bool force = false;
  bool quiet = false;
};

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Horizontal slices of a per-voxel value (top view, +y up), colour-mapped over [0, max]; 0
/// (unobserved) is black. One picture per height fraction, side by side.
core::ColorImage confidenceSlices(const std::vector<float>& c, const core::Grid& g,
                                  const std::vector<double>& fractions, float max_value) {
  std::vector<core::ColorImage> pictures;
  const int scale = std::max(1, 320 / std::max(g.dims.x(), g.dims.y()));
  for (double f : fractions) {
    const int k = std::clamp(static_cast<int>(f * g.dims.z()), 0, g.dims.z() - 1);
    core::DepthImage slice(g.dims.x(), g.dims.y());
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i)
        slice(i, g.dims.y() - 1 - j) = c[static_cast<size_t>(g.index(i, j, k))];
    const core::ColorImage rgb = viz::colorizeDepth(slice, 0.f, max_value);
    pictures.push_back(io::resizeNearest(rgb, rgb.width() * scale, rgb.height() * scale));
  }
  return viz::tile(pictures, static_cast<int>(pictures.size()));
}

void runReconstruct(const ReconstructArgs& a, const std::string& command_line) {
  const auto t_start = std::chrono::steady_clock::now();
  nn::setComputeThreads(a.threads);
  io::StagingDirectory staging(a.out, a.force);  // refuse early if --out exists

  nn::ReconstructionModel model = nn::ReconstructionModel::load(a.model);
  const nn::ModelConfig& config = model.config();
  const core::Dataset dataset = openDatasetArg(a.dataset, a.format);
  if (!a.sensors.empty()) {
    model.useSensors(a.sensors);
  } else if (config.fusion == nn::SensorFusion::kStandard) {
    // The uniform mean has no per-sensor weights: a standard model applies to any sensors. If the
    // dataset has none of the model's, average all of its sensors (and say so).
    bool any = false;
    for (const auto& s : config.sensors)
      for (const auto& d : dataset.sensors) any |= d.info().name == s;
    if (!any) {
      std::vector<std::string> all;
      for (const auto& d : dataset.sensors) all.push_back(d.info().name);
      if (!a.quiet)
        std::fprintf(stderr, "note: the dataset has none of the model's sensors; averaging all %zu of its sensors\n",
                     all.size());
      model.useSensors(all);
    }
  }
  if (!a.quiet)
    std::fprintf(stderr, "semfuse reconstruct: %s with %s (%s fusion, sensors ", dataset.root.c_str(),
                 a.model.c_str(), nn::toString(config.fusion).c_str());
  std::string sensor_list;
  for (const auto& s : config.sensors) sensor_list += (sensor_list.empty() ? "" : ",") + s;
  if (!a.quiet) std::fprintf(stderr, "%s)\n", sensor_list.c_str());
  if (dataset.numLabels() != config.numLabels())
    throw core::ModelError("dataset '" + dataset.root + "' has K = " + std::to_string(dataset.numLabels()) +
                           " labels, model " + a.model + " K = " + std::to_string(config.numLabels()));

  nn::SceneFusionSettings settings;
  settings.voxel_size_m = a.voxel_size_m > 0 ? a.voxel_size_m : config.voxel_size_m;
  settings.band_voxels = config.band_voxels;
  settings.features = config.fusion == nn::SensorFusion::kLearned;
  std::map<std::string, std::unique_ptr<ProgressBar>> bars;
  auto progress = [&](const std::string& stage, size_t done, size_t total) {
    auto& bar = bars[stage];
    if (!bar) bar = std::make_unique<ProgressBar>("fuse " + stage, total, !a.quiet);
    if (done == total) bar->finish(); else bar->update(done);
  };
  const auto t_fuse = std::chrono::steady_clock::now();
  const nn::SceneVolumes scene = nn::fuseScene(dataset, config.sensors, settings, "", progress);
  const double fuse_s = since(t_fuse);
  model.checkCompatible(scene, "dataset '" + dataset.root + "'");
  if (!a.quiet) std::fprintf(stderr, "grid: %s\n", scene.grid.describe().c_str());

  nn::ReconstructOptions ro;
  ro.tile_voxels = a.tile;
  ro.margin_voxels = a.margin;
  std::unique_ptr<ProgressBar> bar;
  ro.progress = [&](size_t done, size_t total) {
    if (!bar) bar = std::make_unique<ProgressBar>("reconstruct", total, !a.quiet);
    bar->update(done);
  };
  const auto t_net = std::chrono::steady_clock::now();
  const nn::Reconstruction r = model.reconstruct(scene, ro);
  if (bar) bar->finish();
  const double net_s = since(t_net);

  // Volumes.
  const auto t_write = std::chrono::steady_clock::now();
  const core::Grid& g = r.grid;
  const int K = r.num_labels;
  std::vector<float> count(static_cast<size_t>(g.numVoxels()), 0.f);
  for (const auto& s : scene.sensors)
    for (size_t v = 0; v < count.size(); ++v) count[v] += s.count[v];
  io::NpzWriter npz;
  npz.add("origin", {3}, std::vector<double>{g.origin_m.x(), g.origin_m.y(), g.origin_m.z()});
  npz.add("voxel_size", {1}, std::vector<double>{g.voxel_size_m});
  npz.add("dims", {3}, std::vector<int32_t>{g.dims.x(), g.dims.y(), g.dims.z()});
  npz.add("labels", volumeShape(g), r.labels.labels);
  npz.add("probabilities", volumeShape(g, K), r.probabilities);
  npz.add("count", volumeShape(g), count);
  for (size_t s = 0; s < r.confidences.size(); ++s)
    npz.add("confidence_" + config.sensors[s], volumeShape(g), r.confidences[s]);
  npz.write(staging.file("volumes.npz"));

  // Confidence pictures: horizontal slices at 20 %, 40 %, 60 % of the height.
  nlohmann::json confidence_json = nlohmann::json::array();
  for (size_t s = 0; s < r.confidences.size(); ++s) {
    const auto& c = r.confidences[s];
    double sum = 0;
    int64_t n = 0;
    float cmax = 0;
    for (size_t v = 0; v < c.size(); ++v)
      if (scene.sensors[static_cast<size_t>(scene.findSensor(config.sensors[s]))].count[v] > 0)
        sum += c[v], ++n, cmax = std::max(cmax, c[v]);
    const std::string file = "confidence_" + fileSafe(config.sensors[s]) + ".png";
    io::writePng(staging.file(file), confidenceSlices(c, g, {0.2, 0.4, 0.6}, std::max(cmax, 1e-6f)));
    confidence_json.push_back({{"sensor", config.sensors[s]}, {"mean_observed", n ? sum / n : 0.0},
                               {"max", cmax}, {"observed_voxels", n}, {"slices", file}});
  }

  // Per-class meshes: the p = 0.5 surface of each class present in the labels.
  std::vector<int64_t> label_counts(K, 0);
  for (uint8_t l : r.labels.labels) ++label_counts[l];
  nlohmann::json meshes = nlohmann::json::array();
  for (int l = 0; l < K - 1; ++l) {
    if (label_counts[l] == 0) continue;
    std::vector<float> p(static_cast<size_t>(g.numVoxels()));
    for (size_t v = 0; v < p.size(); ++v) p[v] = r.probabilities[v * K + l];
    core::TriangleMesh m = mesh::probabilitySurface(p, g);
    if (m.empty()) continue;
    mesh::paint(m, core::labelColor(l, K - 1));
    const std::string file = "mesh_" + fileSafe(dataset.classes[l]) + ".ply";
    io::writePly(staging.file(file), m);
    meshes.push_back({{"file", file}, {"label", dataset.classes[l]}, {"vertices", m.vertices.size()},
                      {"triangles", m.triangles.size()}, {"watertight", mesh::isWatertight(m)}});
  }
  const double write_s = since(t_write);

  nlohmann::json summary;
  summary["semfuse_version"] = SEMFUSE_VERSION;
  summary["command"] = command_line;
  summary["dataset"] = {{"path", dataset.root}, {"name", dataset.name}, {"format", a.format}};
  summary["model"] = {{"path", a.model}, {"config", nn::toJson(config)},
                      {"parameters", model.numParameters()}};
  summary["classes"] = dataset.classes;
  summary["num_labels"] = K;
  summary["free_label"] = K - 1;
  summary["grid"] = gridJson(g);
  summary["sensors"] = config.sensors;
  summary["tiles"] = {{"count", r.tiles}, {"tile_voxels", r.tile_voxels}, {"margin_voxels", r.margin_voxels}};
  summary["confidences"] = confidence_json;
  summary["meshes"] = meshes;
  nlohmann::json counts;
  for (int l = 0; l < K; ++l) counts[l == K - 1 ? "free" : dataset.classes[l]] = label_counts[l];
  summary["label_counts"] = counts;
  // Inference is deterministic; the seed that made the model is recorded with it.
  const nlohmann::json& training = model.training();
  summary["seed"] = training.is_object() && training.contains("seed") ? training["seed"] : nlohmann::json();
  summary["timings_s"] = {{"fuse", fuse_s}, {"network", net_s}, {"write", write_s}, {"total", since(t_start)}};
  io::writeTextFile(staging.file("summary.json"), summary.dump(2) + "\n");
  staging.commit();
  if (!a.quiet)
    std::fprintf(stderr, "wrote %s: volumes.npz, %zu meshes, %zu confidence maps, summary.json (%.1f s; network %.1f s, %d tile(s))\n",
                 a.out.c_str(), meshes.size(), confidence_json.size(), since(t_start), net_s, r.tiles);
}

}  // namespace

void registerReconstructCommand(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* cmd = app.add_subcommand(
      "reconstruct", "Fuse a dataset and run a trained model: labelled voxels, class meshes, confidences");
  cmd->footer(R"(Outputs (in --out): volumes.npz (labels, probabilities [z, y, x, K], count, and
confidence_<sensor> for learned-confidence models), mesh_<class>.ply (p = 0.5 surface of each
class, watertight), confidence_<sensor>.png (horizontal slices at 20/40/60 % height), summary.json.
The whole scene is processed at once when it fits half the available memory, else in tiles
(--tile) with --margin voxels of overlap (docs/model.md). Without --model the shipped default
model (models/default.pt, standard fusion of a kinect-like sensor on generated rooms) is used.

Examples:
  semfuse reconstruct --out out/room                          # built-in room, default model
  semfuse reconstruct --dataset sim/scene_0012 --model kinect.pt --out out/s12
  semfuse reconstruct --dataset sim/scene_0012 --model ks.pt --out out/s12-learned
  semfuse eval --pred out/s12 --gt sim/scene_0012)");
  cmd->add_option("--dataset,-d", args->dataset, "Dataset (native directory, other layouts, builtin:room)")->capture_default_str();
  cmd->add_option("--model,-m", args->model, "Model checkpoint (semfuse train)")->capture_default_str();
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist unless --force)")->required();
  cmd->add_option("--sensors", args->sensors, "Sensors to average (standard models only; default: the model's)")->delimiter(',');
  cmd->add_option("--voxel-size", args->voxel_size_m, "Voxel size (default: the model's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--format", args->format, "Dataset layout")
      ->check(CLI::IsMember({"auto", "native", "7scenes", "tum", "scannet"}))->capture_default_str();
  cmd->add_option("--tile", args->tile, "Tile size in x/y (voxels; 0: automatic from memory)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--margin", args->margin, "Tile overlap on every side (voxels)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--threads,-j", args->threads, "Compute threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--force", args->force, "Replace --out if it exists");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->callback([args] {
    runReconstruct(*args, "semfuse reconstruct --dataset " + args->dataset + " --model " + args->model +
                              " --out " + args->out);
  });
}

}  // namespace semfuse::cli
