#include "pipeline/training_data.h"

#include "eval/metrics.h"
#include "io/dataset_reader.h"
#include "io/splits.h"
#include "pipeline/model_input.h"

#include <memory>
#include <stdexcept>

namespace semfuse::pipeline {

nn::ValidationScores validationScores(const nn::ReconstructionModel& model,
                                      const std::vector<core::SceneVolumes>& scenes) {
  double sa_n = 0, sa_d = 0, fa_n = 0, fa_d = 0, tp_n = 0, tp_d = 0;
  for (const auto& scene : scenes) {
    const nn::Reconstruction r = model.reconstruct(scene);
    const std::vector<uint8_t> obs = scene.observed();
    const eval::VolumeMetrics m = eval::evaluateVolumes(r.labels, *scene.ground_truth, scene.labels, &obs);
    sa_n += m.semantic_accuracy * m.gt_occupied;
    sa_d += m.gt_occupied;
    fa_n += m.free_accuracy * m.gt_free;
    fa_d += m.gt_free;
    tp_n += m.completion_tp_rate * m.gt_surface;
    tp_d += m.gt_surface;
  }
  return {sa_d ? sa_n / sa_d : 0, fa_d ? fa_n / fa_d : 0, tp_d ? tp_n / tp_d : 0};
}

nn::TrainingSceneLoader trainingSceneLoader(const SceneLoadProgressFn& progress) {
  return [progress](const nn::TrainingOptions& o) {
    const std::string cache = o.cache_dir.empty() ? o.data_dir + "/.cache" : o.cache_dir;
    const core::SceneSplits splits = io::readSplits(o.data_dir);
    if (splits.train.empty()) throw std::invalid_argument(o.data_dir + "/splits.json: no training scenes");
    ModelInputSettings settings;
    settings.band_voxels = o.band_voxels;
    settings.frame_step = o.frame_step;
    settings.features = o.fusion == nn::SensorFusion::kLearned;
    const size_t total = splits.train.size() + splits.val.size();
    size_t done = 0;
    auto load = [&](const std::string& name) {
      if (progress) progress(name, done, total);
      const std::string dir = o.data_dir + "/" + name;
      const core::Dataset ds = io::openDataset(dir);
      if (!ds.ground_truth) throw std::invalid_argument(dir + ": scene has no ground truth");
      settings.voxel_size_m = ds.ground_truth->grid.voxel_size_m;
      core::SceneVolumes scene = fuseModelInput(ds, o.sensors, settings, cache + "/" + name);
      if (o.visible_target) {
        scene.ground_truth = ds.visibleGroundTruth();
        if (!scene.ground_truth)
          throw std::invalid_argument(dir + ": training against the visible ground truth needs its "
                                            "visibility mask (simulate it anew)");
      }
      ++done;
      return scene;
    };
    nn::TrainingScenes scenes;
    scenes.train_names = splits.train;
    for (const auto& name : splits.train) scenes.train.push_back(load(name));
    auto val = std::make_shared<std::vector<core::SceneVolumes>>();
    for (const auto& name : splits.val) val->push_back(load(name));
    if (progress) progress("", done, total);
    scenes.num_val = val->size();
    if (!val->empty())
      scenes.validate = [val](const nn::ReconstructionModel& model) { return validationScores(model, *val); };
    return scenes;
  };
}

}  // namespace semfuse::pipeline
