#include "learned/training_data.h"

#include "eval/metrics.h"
#include "io/dataset_reader.h"
#include "io/scene_cache.h"
#include "io/splits.h"
#include "pipeline/fusion_weights.h"
#include "pipeline/model_input.h"

#include <memory>
#include <stdexcept>

namespace semfuse::pipeline {

namespace {

/// SA, FA and TP counts summed over scenes (not a mean of per-scene ratios).
struct PooledScores {
  double sa = 0, occupied = 0, fa = 0, free = 0, tp = 0, surface = 0;

  void add(const nn::ReconstructionModel& model, const core::SceneVolumes& scene) {
    const nn::Reconstruction r = model.reconstruct(scene);
    const std::vector<uint8_t> obs = scene.observed();
    const eval::VolumeMetrics m = eval::evaluateVolumes(r.labels, *scene.ground_truth, scene.labels, &obs);
    sa += m.semantic_accuracy * m.gt_occupied, occupied += m.gt_occupied;
    fa += m.free_accuracy * m.gt_free, free += m.gt_free;
    tp += m.completion_tp_rate * m.gt_surface, surface += m.gt_surface;
  }
  nn::ValidationScores scores() const {
    return {occupied ? sa / occupied : 0, free ? fa / free : 0, surface ? tp / surface : 0};
  }
};

}  // namespace

nn::ValidationScores validationScores(const nn::ReconstructionModel& model,
                                      const std::vector<core::SceneVolumes>& scenes) {
  PooledScores pooled;
  for (const auto& scene : scenes) pooled.add(model, scene);
  return pooled.scores();
}

namespace {

/// A training scene read crop by crop from its crops files (fused and written first if needed).
nn::TrainingScene trainingScene(const std::string& name, const core::Dataset& ds, core::LabelVolume ground_truth,
                                const nn::TrainingOptions& o, const ModelInputSettings& settings,
                                const std::string& cache) {
  const core::Grid grid = ground_truth.grid;
  const int K = ds.labels.numLabels();
  bool complete = true;
  for (const auto& s : o.sensors)
    complete &= io::SensorCropReader::matches(io::sceneCropsPath(cache, s, sensorCacheKey(settings, s)), grid, K,
                                              settings.features);
  if (!complete) {
    const core::SceneVolumes fused = fuseModelInput(ds, o.sensors, settings, cache);
    if (!(fused.grid == grid)) throw std::invalid_argument(ds.root + ": fused on another grid than its ground truth's");
    for (const auto& v : fused.sensors)
      io::writeSensorCrops(io::sceneCropsPath(cache, v.name, sensorCacheKey(settings, v.name)), grid, v, K);
  }
  std::vector<io::SensorCropReader> readers;
  for (const auto& s : o.sensors)
    readers.emplace_back(io::sceneCropsPath(cache, s, sensorCacheKey(settings, s)), grid, K, settings.features);
  nn::TrainingScene t;
  t.name = name;
  t.grid = grid;
  t.labels = ds.labels;
  t.ground_truth = std::move(ground_truth);
  t.sensors = o.sensors;
  t.read = [readers, sensors = o.sensors](const Eigen::Vector3i& b, const Eigen::Vector3i& e) {
    std::vector<core::SensorVolumes> out;
    for (size_t i = 0; i < readers.size(); ++i) out.push_back(readers[i].read(sensors[i], b, e));
    return out;
  };
  return t;
}

}  // namespace

nn::TrainingSceneLoader trainingSceneLoader(const SceneLoadProgressFn& progress) {
  return [progress](const nn::TrainingOptions& o) {
    const std::string cache = o.cache_dir.empty() ? o.data_dir + "/.cache" : o.cache_dir;
    const core::SceneSplits splits = io::readSplits(o.data_dir);
    if (splits.train.empty()) throw std::invalid_argument(o.data_dir + "/splits.json: no training scenes");
    ModelInputSettings settings;
    settings.band_voxels = o.band_voxels;
    settings.frame_step = o.frame_step;
    if (o.split_views) settings.split_views = o.sensors;
    settings.features = o.fusion == nn::SensorFusion::kLearned;
    settings.geometry_only = o.geometry_only;
    const size_t total = splits.train.size() + splits.val.size();
    size_t done = 0;
    // The dataset and its training target (the full or the visible ground truth).
    auto open = [&](const std::string& name) {
      if (progress) progress(name, done++, total);
      const std::string dir = o.data_dir + "/" + name;
      core::Dataset ds = io::openDataset(dir);
      if (o.geometry_only) ds = core::geometryOnly(std::move(ds));
      if (!ds.ground_truth) throw std::invalid_argument(dir + ": scene has no ground truth");
      std::optional<core::LabelVolume> target = o.visible_target ? ds.visibleGroundTruth() : ds.ground_truth;
      if (!target)
        throw std::invalid_argument(dir + ": training against the visible ground truth needs its "
                                          "visibility mask (simulate it anew)");
      return std::make_pair(std::move(ds), std::move(*target));
    };
    nn::TrainingScenes scenes;
    for (const auto& name : splits.train) {
      auto [ds, target] = open(name);
      if (o.confidence_prior && scenes.depth_sigma.empty())
        for (const auto& s : o.sensors) scenes.depth_sigma.push_back(depthSigmaPolynomial(ds.sensor(s).info()));
      settings.voxel_size_m = target.grid.voxel_size_m;
      scenes.train.push_back(trainingScene(name, ds, std::move(target), o, settings, cache + "/" + name));
    }
    // Validation scenes are fused (into the cache) now and read back from it at each validation.
    std::vector<std::string> val_dirs;
    for (const auto& name : splits.val) {
      auto [ds, target] = open(name);
      settings.voxel_size_m = target.grid.voxel_size_m;
      fuseModelInput(ds, o.sensors, settings, cache + "/" + name);
      val_dirs.push_back(name);
    }
    if (progress) progress("", done, total);
    scenes.num_val = val_dirs.size();
    if (!val_dirs.empty())
      scenes.validate = [o, settings, cache, val_dirs](const nn::ReconstructionModel& model) {
        PooledScores pooled;  // one scene held at a time
        for (const auto& name : val_dirs) {
          core::Dataset ds = io::openDataset(o.data_dir + "/" + name);
          if (o.geometry_only) ds = core::geometryOnly(std::move(ds));
          ModelInputSettings s = settings;
          s.voxel_size_m = ds.ground_truth->grid.voxel_size_m;
          core::SceneVolumes scene = fuseModelInput(ds, o.sensors, s, cache + "/" + name);
          if (o.visible_target) scene.ground_truth = ds.visibleGroundTruth();
          pooled.add(model, scene);
        }
        return pooled.scores();
      };
    return scenes;
  };
}

}  // namespace semfuse::pipeline
