#include "learned/reconstruct_job.h"

#include "core/error.h"
#include "core/timer.h"
#include "io/image_io.h"
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "mesh/class_surfaces.h"
#include "pipeline/model_input.h"
#include "pipeline/report.h"
#include "pipeline/result_files.h"
#include "viz/image_views.h"

#include <algorithm>
#include <filesystem>

namespace semfuse::pipeline {

namespace {

/// Horizontal slices of a per-voxel value (top view, +y up), colour-mapped over [0, max]; 0
/// (unobserved) is black. One picture per height fraction, side by side.
core::ColorImage horizontalSlices(const std::vector<float>& c, const core::Grid& g,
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

/// Confidence pictures (slices at 20 %, 40 %, 60 % of the height) and their summary records.
nlohmann::json writeConfidences(const std::string& dir, const nn::Reconstruction& r,
                                const core::SceneTiles& input, const std::vector<std::string>& sensors) {
  nlohmann::json records = nlohmann::json::array();
  for (size_t s = 0; s < r.confidences.size(); ++s) {
    const std::vector<float> count = input.count(static_cast<size_t>(input.findSensor(sensors[s])));
    const ConfidenceStats stats = confidenceStats(r.confidences[s], count);
    const std::string file = "confidence_" + fileSafe(sensors[s]) + ".png";
    io::writePng(dir + "/" + file,
                 horizontalSlices(r.confidences[s], r.grid, {0.2, 0.4, 0.6}, std::max(stats.max, 1e-6f)));
    records.push_back({{"sensor", sensors[s]}, {"mean_observed", stats.mean_observed}, {"max", stats.max},
                       {"observed_voxels", stats.observed_voxels}, {"slices", file}});
  }
  return records;
}

}  // namespace

std::string defaultModelPath(const std::string& models_dir, const std::vector<std::string>& sensors,
                             const core::LabelSet& dataset_labels) {
  const bool geometry = dataset_labels.isGeometry();
  std::vector<std::string> candidates;
  if (!sensors.empty()) {
    std::string set;
    for (const auto& s : sensors) set += (set.empty() ? "" : "+") + s;
    candidates = geometry ? std::vector<std::string>{set + ".geometry.pt"}
                          : std::vector<std::string>{set + ".learned.pt", set + ".standard.pt"};
  }
  candidates.push_back(geometry ? "kinect.geometry.pt" : "kinect.standard.pt");
  for (const auto& name : candidates) {
    const std::string path = models_dir + "/" + name;
    if (std::filesystem::exists(path)) return path;
  }
  std::string looked;
  for (const auto& name : candidates) looked += (looked.empty() ? "" : ", ") + name;
  throw core::ModelError(models_dir + ": no shipped model for " + (geometry ? "depth without semantics" : "these sensors") +
                         " (looked for " + looked + "); give --model");
}

SensorChoice chooseSensors(const nn::ModelConfig& model, const core::Dataset& dataset,
                           const std::vector<std::string>& requested) {
  SensorChoice choice;
  if (!requested.empty()) {
    choice.sensors = requested;
    return choice;
  }
  if (model.fusion != nn::SensorFusion::kStandard) return choice;
  for (const auto& s : model.sensors)
    for (const auto& d : dataset.sensors)
      if (d.info().name == s) return choice;
  for (const auto& d : dataset.sensors) choice.sensors.push_back(d.info().name);
  choice.averages_all_of_the_dataset = true;
  return choice;
}

ConfidenceStats confidenceStats(const std::vector<float>& c, const std::vector<float>& count) {
  ConfidenceStats stats;
  double sum = 0;
  for (size_t v = 0; v < c.size(); ++v)
    if (count[v] > 0) sum += c[v], ++stats.observed_voxels, stats.max = std::max(stats.max, c[v]);
  stats.mean_observed = stats.observed_voxels ? sum / static_cast<double>(stats.observed_voxels) : 0.0;
  return stats;
}

ReconstructedScene reconstructDataset(nn::ReconstructionModel& model, const std::string& model_path,
                                      const core::Dataset& dataset, const ReconstructRequest& request,
                                      const JobProgress& progress) {
  const nn::ModelConfig& config = model.config();
  const SensorChoice choice = chooseSensors(config, dataset, request.sensors);
  if (choice.averages_all_of_the_dataset)
    progress.report("note: the dataset has none of the model's sensors; averaging all " +
                    std::to_string(choice.sensors.size()) + " of its sensors");
  if (!choice.sensors.empty()) model.useSensors(choice.sensors);
  std::string sensor_list;
  for (const auto& s : config.sensors) sensor_list += (sensor_list.empty() ? "" : ",") + s;
  progress.report("semfuse reconstruct: " + dataset.root + " with " + model_path + " (" +
                  nn::toString(config.fusion) + " fusion, sensors " + sensor_list + ")");
  const std::string mismatch = dataset.labels.mismatch(config.labels);
  if (!mismatch.empty())
    throw core::ModelError("dataset '" + dataset.root + "' does not have the classes of model " +
                           model_path + ": " + mismatch);

  const bool hand_crafted = request.weighting != FusionWeighting::kModel;
  if (hand_crafted && config.fusion == nn::SensorFusion::kLearned)
    throw std::invalid_argument("--weighting " + toString(request.weighting) +
                                " applies to standard-fusion models; " + model_path + " learns its own confidences");
  ModelInputSettings settings;
  settings.voxel_size_m = request.voxel_size_m > 0 ? request.voxel_size_m : config.voxel_size_m;
  settings.band_voxels = config.band_voxels;
  // Learned confidences take the features; hand-crafted weights the mean depths fused with them.
  settings.features = config.fusion == nn::SensorFusion::kLearned || hand_crafted;
  settings.frame_step = request.frame_step;
  if (request.split_views) settings.split_views = config.sensors;
  settings.bounds_m = request.bounds_m;
  const core::Stopwatch fusing;
  const fusion::ProgressFn fuse_progress = [&](const std::string& stage, size_t done, size_t n) {
    if (progress.stage) progress.stage("fuse " + stage, done, n);
  };
  ReconstructedScene out;
  out.split_views = settings.split_views;
  out.input = fuseModelInputTiles(dataset, config.sensors, settings, fuse_progress);
  if (hand_crafted)
    out.input->setCutTransform([&dataset, w = request.weighting](core::SceneVolumes& tile) {
      applyFusionWeighting(tile, dataset, w);
    });
  out.fuse_seconds = fusing.seconds();
  model.checkCompatible(*out.input, "dataset '" + dataset.root + "'");
  progress.report("grid: " + out.input->grid().describe());

  nn::ReconstructOptions ro;
  ro.tile_voxels = request.tile_voxels;
  ro.margin_voxels = request.margin_voxels;
  ro.border_voxels = request.border_voxels;
  if (ro.border_voxels < 0)
    ro.border_voxels = modelInputGrid(dataset, settings).source == "observed" ? kObservedBoxBorder : 0;
  ro.progress = [&](size_t done, size_t n) {
    if (progress.stage) progress.stage("reconstruct", done, n);
  };
  const core::Stopwatch network;
  out.reconstruction = model.reconstruct(*out.input, ro);
  out.network_seconds = network.seconds();
  return out;
}

ReconstructReport reconstructToDirectory(nn::ReconstructionModel& model, const std::string& model_path,
                                         const core::Dataset& dataset, const ReconstructRequest& request,
                                         const JobInfo& info, const std::string& dir,
                                         const JobProgress& progress) {
  const core::Stopwatch total;
  const ReconstructedScene run = reconstructDataset(model, model_path, dataset, request, progress);
  const nn::ModelConfig& config = model.config();
  const core::SceneTiles& input = *run.input;
  const nn::Reconstruction& r = run.reconstruction;
  const double fuse_s = run.fuse_seconds, net_s = run.network_seconds;

  const core::Stopwatch writing;
  const int K = r.num_labels;
  io::ResultVolumesWriter volumes(r.grid);
  volumes.add("labels", r.labels.labels);
  volumes.add("probabilities", r.probabilities, K);
  volumes.add("count", input.totalCount());
  for (size_t s = 0; s < r.confidences.size(); ++s) volumes.add("confidence_" + config.sensors[s], r.confidences[s]);
  volumes.write(dir + "/volumes.npz");
  const nlohmann::json confidences = writeConfidences(dir, r, input, config.sensors);
  const nlohmann::json meshes =
      writeClassMeshes(dir, mesh::probabilityClassSurfaces(r.probabilities, r.labels, dataset.labels), dataset.labels);
  const double write_s = writing.seconds();

  nlohmann::json summary = io::summaryHeader(
      SEMFUSE_VERSION, info.command_line,
      {{"path", dataset.root}, {"name", dataset.name}, {"format", info.dataset_format}}, dataset.labels, r.grid);
  summary["model"] = {{"path", model_path}, {"config", nn::toJson(config)}, {"parameters", model.numParameters()}};
  summary["sensors"] = config.sensors;
  summary["frame_step"] = request.frame_step;
  summary["weighting"] = toString(request.weighting);
  summary["split_views"] = run.split_views;
  summary["tiles"] = {{"count", r.tiles}, {"without_data", r.tiles_without_data}, {"tile_voxels", r.tile_voxels},
                      {"margin_voxels", r.margin_voxels}, {"border_voxels", r.border_voxels}};
  summary["confidences"] = confidences;
  summary["meshes"] = meshes;
  summary["label_counts"] = io::labelCountsJson(r.labels.labels, dataset.labels);
  // Inference is deterministic; the seed that made the model is recorded with it.
  const nlohmann::json& training = model.training();
  summary["seed"] = training.is_object() && training.contains("seed") ? training["seed"] : nlohmann::json();
  summary["timings_s"] = {{"fuse", fuse_s}, {"network", net_s}, {"write", write_s}, {"total", total.seconds()}};
  io::writeSummary(dir, summary);
  writeReport(dir);
  return {r.grid, meshes.size(), confidences.size(), r.tiles, r.tiles_without_data, net_s};
}

}  // namespace semfuse::pipeline
