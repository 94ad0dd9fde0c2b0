#pragma once
/// @file The scenes a training run learns from: the train and val scenes of a generated
/// dataset (splits.json), fused for the run's sensors and cached, and the validation that
/// scores a model on the val scenes.

#include "core/scene_volumes.h"
#include "nn/trainer.h"

#include <functional>
#include <string>
#include <vector>

namespace semfuse::pipeline {

/// (scene name, scenes done, total), before each scene is loaded; "" when all are done.
using SceneLoadProgressFn = std::function<void(const std::string& scene, size_t done, size_t total)>;

/// A loader for nn::Trainer: reads options.data_dir/splits.json, opens each train and val scene
/// (which must have ground truth, and its visibility mask for --target visible), fuses
/// options.sensors on the ground truth's grid with the run's band and frame step (features for
/// learned fusion) into the cache (options.cache_dir, default DATA/.cache/<scene>). Training
/// scenes are then read crop by crop from uncompressed crops files through memory maps
/// (io/scene_cache.h), and each validation reads its scenes back from the cache one at a time,
/// so that memory does not grow with the number of scenes. Throws core::IoError /
/// std::invalid_argument naming the scene or file.
nn::TrainingSceneLoader trainingSceneLoader(const SceneLoadProgressFn& progress = {});

/// SA, FA and completion TP rate of `model` on `scenes`, pooled over them (counts summed, not a
/// mean of per-scene ratios).
nn::ValidationScores validationScores(const nn::ReconstructionModel& model,
                                      const std::vector<core::SceneVolumes>& scenes);

}  // namespace semfuse::pipeline
