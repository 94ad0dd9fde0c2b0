#include "training_options.h"

#include <CLI/CLI.hpp>

namespace semfuse::cli {

void TrainingChoices::applyTo(nn::TrainingOptions& o) const {
  if (!features.empty()) o.features = nn::FeatureSelection::parse(features);
  o.fusion = fusion == "auto" ? (features.empty() ? nn::SensorFusion::kStandard : nn::SensorFusion::kLearned)
                              : nn::parseSensorFusion(fusion);
  o.visible_target = target == "visible";
  o.crop_sampling = nn::parseCropSampling(crop_sampling);
  o.class_weighting = nn::parseClassWeighting(class_weighting);
  o.schedule = nn::parseSchedule(schedule);
  o.confidence_prior = confidence_prior == "inverse-variance";
}

void addTrainingOptions(CLI::App& cmd, nn::TrainingOptions& o, TrainingChoices& c) {
  o.sensors = {"kinect"};
  cmd.add_option("--data,-d", o.data_dir, "Generated scenes (semfuse simulate output)");
  cmd.add_option("--sensors", o.sensors, "Sensors, comma-separated")->delimiter(',')->capture_default_str();
  cmd.add_option("--features", c.features, "Confidence features: groups d,g,n,o,z[,count] (learned fusion; docs/model.md)");
  cmd.add_option("--confidence-prior", c.confidence_prior,
                 "Learned fusion: none | inverse-variance (confidences learn a correction of each sensor's "
                 "1/sigma_z(D)^2 from its noise model, docs/model.md)")
      ->check(CLI::IsMember({"none", "inverse-variance"}))->capture_default_str();
  cmd.add_option("--fusion", c.fusion, "standard | learned | auto (learned iff --features)")
      ->check(CLI::IsMember({"auto", "standard", "learned"}))->capture_default_str();
  cmd.add_option("--epochs,-e", o.epochs, "Epochs")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd.add_option("--batch,-b", o.batch, "Crops per batch")->check(CLI::Range(1, 1024))->capture_default_str();
  cmd.add_option("--accumulate", o.accumulate, "Batches per optimiser step (gradients summed)")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  cmd.add_option("--crop", o.crop, "Crop edge (voxels)")->check(CLI::Range(4, 512))->capture_default_str();
  cmd.add_option("--crops-per-scene", o.crops_per_scene, "Crops per scene and epoch")->check(CLI::Range(1, 10000))->capture_default_str();
  cmd.add_option("--crop-sampling", c.crop_sampling, "surface (around ground-truth surfaces) | uniform")
      ->check(CLI::IsMember({"surface", "uniform"}))->capture_default_str();
  cmd.add_option("--class-weighting", c.class_weighting, "none | inverse-sqrt (of the class frequency, in L_s)")
      ->check(CLI::IsMember({"none", "inverse-sqrt"}))->capture_default_str();
  cmd.add_option("--levels", o.levels, "Multigrid levels L")->check(CLI::Range(1, 6))->capture_default_str();
  cmd.add_option("--iterations", o.iterations, "Unrolled iterations N")->check(CLI::Range(0, 10000))->capture_default_str();
  cmd.add_option("--lr", o.learning_rate, "Adam learning rate")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_option("--warmup-steps", o.warmup_steps, "Optimiser steps of linear warm-up")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd.add_option("--schedule", c.schedule, "After the warm-up: step (--lr-decay-every) | cosine (to --min-lr)")
      ->check(CLI::IsMember({"step", "cosine"}))->capture_default_str();
  cmd.add_option("--min-lr", o.min_learning_rate, "Final learning rate of the cosine schedule")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd.add_option("--lr-decay-every", o.lr_decay_every, "Epochs between learning-rate decays (0: constant)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd.add_option("--lr-decay", o.lr_decay, "Factor of each learning-rate decay")->check(CLI::Range(1e-6, 1.0))->capture_default_str();
  cmd.add_option("--ema", o.ema_decay, "Decay of the weights' moving average (0: none); validation uses it")
      ->check(CLI::Range(0.0, 0.999999))->capture_default_str();
  cmd.add_option("--free-weight", o.free_weight, "Weight of the free-space loss")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd.add_option("--seed,-s", o.seed, "Seed of initialisation and crops")->capture_default_str();
  cmd.add_option("--validate-every", o.validate_every, "Epochs between validations (0: never)")->capture_default_str();
  cmd.add_option("--checkpoint-every", o.checkpoint_every, "Epochs between checkpoints")->capture_default_str();
  cmd.add_option("--init-from", o.init_from, "Standard model to start the reconstruction network from");
  cmd.add_option("--cache", o.cache_dir, "Cache of fused scenes (default DATA/.cache)");
  cmd.add_option("--band", o.band_voxels, "Fusion band half-width (voxels)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_option("--frame-step", o.frame_step, "Fuse every k-th frame of each scene (the paper's protocol: 10)")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  cmd.add_flag("--split-views", o.split_views,
               "The --sensors split each trajectory: the i-th of n fuses only the i-th of n consecutive "
               "parts of its frames (the paper's \"half\" rows)");
  cmd.add_option("--target", c.target, "Loss target: full (completion) or visible ground truth")
      ->check(CLI::IsMember({"full", "visible"}))->capture_default_str();
  cmd.add_flag("--geometry", o.geometry_only,
               "Merge the classes into 'occupied' and drop the frames' 2D labels: a K = 2 model for depth "
               "without semantics (7-Scenes, TUM)");
}

}  // namespace semfuse::cli
