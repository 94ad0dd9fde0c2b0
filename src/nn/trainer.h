#pragma once
/// @file Training a semantic fusion model (docs/method.md §6): augmented random crops of fused
/// scenes, the loss L_s + λ_f L_f, Adam, validation, checkpoints that resume exactly.
/// Torch-free interface. The scenes come from outside (learned/training_data.h fuses and caches
/// them), so that nn depends on core alone.

#include "core/scene_volumes.h"
#include "nn/model_config.h"
#include "nn/reconstruction_model.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::nn {

struct TrainingOptions {
  /// A `semfuse simulate` output: splits.json and one native dataset with ground truth per scene.
  /// Recorded for resume; read by the scene loader, not by the trainer.
  std::string data_dir;
  /// Cached fused volumes per scene and sensor; empty: DATA/.cache (the loader's).
  std::string cache_dir;
  std::vector<std::string> sensors;
  SensorFusion fusion = SensorFusion::kStandard;
  FeatureSelection features;
  /// Learned fusion: confidences as a learned correction of each sensor's inverse-variance
  /// weight (ModelConfig::depth_sigma, from the loader's TrainingScenes::depth_sigma).
  bool confidence_prior = false;
  int levels = 3;
  int iterations = 50;
  int epochs = 1000;           ///< one epoch = crops_per_scene crops from every training scene
  int crops_per_scene = 1;
  int batch = 4;
  /// Batches whose gradients are summed before each optimiser step: the effective batch is
  /// batch × accumulate crops at the memory of `batch`.
  int accumulate = 1;
  int crop = 24;               ///< crop edge in voxels (rounded up to the level multiple)
  /// Where crops are drawn: kUniform anywhere in the scene (retrying mostly-unknown ones);
  /// kSurface around a ground-truth surface voxel (occupied, with a free neighbour; occupied
  /// if there is none) drawn uniformly, so that no crop is without occupied voxels.
  enum class CropSampling { kUniform, kSurface };
  CropSampling crop_sampling = CropSampling::kSurface;
  /// Weight of each class in L_s: kNone (every voxel alike) or kInverseSqrtFrequency
  /// (w_l ∝ f_l^−½ over the training scenes' occupied voxels, normalised so that the
  /// frequency-weighted mean weight is 1), so that rare classes are not drowned by walls.
  enum class ClassWeighting { kNone, kInverseSqrtFrequency };
  ClassWeighting class_weighting = ClassWeighting::kNone;
  double learning_rate = 1e-4;
  /// Linear warm-up over the first warmup_steps optimiser steps (0: none).
  int warmup_steps = 0;
  /// After the warm-up: kStep, the step decay below; kCosine, a cosine from learning_rate to
  /// min_learning_rate over the remaining steps of the run.
  enum class Schedule { kStep, kCosine };
  Schedule schedule = Schedule::kStep;
  double min_learning_rate = 0;
  /// Decay of an exponential moving average of the weights after every optimiser step (0: none);
  /// validation and the best checkpoint then use the averaged weights.
  double ema_decay = 0;
  /// Step decay: epoch e (1-based) trains at learning_rate · lr_decay^⌊(e−1) / lr_decay_every⌋;
  /// lr_decay_every = 0 keeps the rate constant.
  int lr_decay_every = 0;
  double lr_decay = 0.1;
  /// The learning rate of epoch `epoch` (1-based) under the step decay above.
  double learningRateAt(int epoch) const;
  /// The learning rate of optimiser step `step` (0-based over the run of `total_steps`) in
  /// epoch `epoch`: the warm-up, then the schedule.
  double learningRate(int epoch, int64_t step, int64_t total_steps) const;
  double free_weight = 1.5;    ///< λ_f of L = L_s + λ_f L_f
  double band_voxels = 2.0;
  /// Fuse every k-th frame of each training scene (the paper's protocol: k = 10).
  int frame_step = 1;
  /// The sensors split each trajectory into consecutive parts, the i-th sensor fusing the i-th
  /// (the paper's "half" rows; the loader's concern).
  bool split_views = false;
  /// Train against the visible ground truth (what a dense perfect trajectory observes, the
  /// paper's ScanNet protocol) instead of the full one (the loader's concern).
  bool visible_target = false;
  /// Merge the scenes' classes into "occupied" (core::geometryOnly): a K = 2 model for depth
  /// without semantics (the loader's concern).
  bool geometry_only = false;
  uint64_t seed = 0;
  int validate_every = 10;     ///< epochs; 0: never. Each validation that beats the best so far
                               ///< (checkpointScore) also writes bestCheckpointPath(checkpoint).
  int checkpoint_every = 10;   ///< epochs; the last epoch always writes one
  /// A standard model whose reconstruction network initialises this one (learned confidences
  /// on top of a pretrained network, paper §4).
  std::string init_from;
};

nlohmann::json toJson(const TrainingOptions& options);
/// Parse and name the enumerations ("uniform"/"surface", "none"/"inverse-sqrt", "step"/"cosine");
/// the parsers throw std::invalid_argument naming the bad value.
std::string toString(TrainingOptions::CropSampling v);
std::string toString(TrainingOptions::ClassWeighting v);
std::string toString(TrainingOptions::Schedule v);
TrainingOptions::CropSampling parseCropSampling(const std::string& s);
TrainingOptions::ClassWeighting parseClassWeighting(const std::string& s);
TrainingOptions::Schedule parseSchedule(const std::string& s);
TrainingOptions trainingOptionsFromJson(const nlohmann::json& j);

struct StepLosses {
  double loss = 0, semantic = 0, free = 0;  ///< L, L_s, L_f
};

struct EpochRecord {
  int epoch = 0;  ///< 1-based
  int steps = 0;
  StepLosses mean;  ///< over the epoch's steps
  double seconds = 0;
  double learning_rate = 0;  ///< of the epoch's last step
  /// Validation (every validate_every epochs): SA, FA and completion TP rate over the val scenes.
  std::optional<double> val_sa, val_fa, val_tp;
};

struct TrainingProgress {
  int epoch = 0, epochs = 0;
  int64_t step = 0, total_steps = 0;  ///< over the whole run
  StepLosses last;
  std::string stage;  ///< "train", "validate", "checkpoint"
};

/// Where a run checkpointed to `checkpoint` keeps its best validation: "m.pt" → "m.best.pt"
/// (any other name gets ".best.pt" appended).
std::string bestCheckpointPath(const std::string& checkpoint);

/// Scores of a model on the validation scenes: SA, FA and completion TP rate, pooled over them.
using ValidationScores = std::array<double, 3>;

/// What picks the best checkpoint: (SA + FA) / 2. SA alone rewards a network that calls every
/// voxel occupied (a K = 2 network does so early in training: SA 0.94 at FA 0.63 against the
/// full ground truth); the mean with FA is the accuracy balanced over occupied and free voxels.
double checkpointScore(const ValidationScores& scores);

/// A training scene, read box by box so that a run over many scenes holds only its crops: the
/// grid, label set and ground truth (one byte per voxel) in memory, the sensors' volumes behind
/// `read` (learned/training_data.h maps them from files; inMemory holds them).
struct TrainingScene {
  std::string name;  ///< for error messages
  core::Grid grid;
  core::LabelSet labels;
  std::optional<core::LabelVolume> ground_truth;  ///< on `grid`
  std::vector<std::string> sensors;               ///< what `read` returns, in this order
  /// The sensors' volumes (mean data term, count, features if fused with them; channel last as
  /// in core::SensorVolumes) of the voxel box [begin, end) (x, y, z), inside the grid.
  std::function<std::vector<core::SensorVolumes>(const Eigen::Vector3i& begin, const Eigen::Vector3i& end)> read;

  /// A scene whose volumes are held in memory.
  static TrainingScene inMemory(core::SceneVolumes volumes, std::string name = "");
};

/// What a run trains and validates on.
struct TrainingScenes {
  std::vector<TrainingScene> train;          ///< with the model's sensors and ground truth
  size_t num_val = 0;                        ///< validation scenes behind `validate`
  /// Each sensor's depth noise as a quadratic (pipeline::depthSigmaPolynomial), in the
  /// options' sensor order: what a run with TrainingOptions::confidence_prior needs.
  std::vector<core::DepthSigmaPolynomial> depth_sigma;
  /// Scores the model on the validation scenes; empty when there are none.
  std::function<ValidationScores(const ReconstructionModel&)> validate;
};

/// Produces the scenes of a run from its options (data_dir, sensors, fusion, band).
using TrainingSceneLoader = std::function<TrainingScenes(const TrainingOptions&)>;

class Trainer {
 public:
  using ProgressFn = std::function<void(const TrainingProgress&)>;

  /// Loads the scenes through `load` and creates a fresh model from options.seed. Throws
  /// std::invalid_argument naming the offending scene when their classes or voxel sizes
  /// differ; errors of the loader propagate.
  Trainer(const TrainingOptions& options, const TrainingSceneLoader& load);
  /// Continues the run saved in `checkpoint` (written by save()); `epochs` > 0 replaces the
  /// target epoch count. The run ends where an uninterrupted one would.
  static Trainer resume(const std::string& checkpoint, int epochs, const TrainingSceneLoader& load);
  /// How far the run saved in `checkpoint` got, read without its data, so that resuming a
  /// finished run costs nothing (its scenes may be gone). Throws core::ModelError as resume().
  struct SavedProgress {
    int epochs_done = 0;
    int epochs = 0;  ///< the run's target
  };
  static SavedProgress savedProgress(const std::string& checkpoint);
  Trainer(Trainer&&) noexcept;
  ~Trainer();

  /// Trains until options().epochs, validating and checkpointing to `checkpoint_path` as
  /// configured, and writing the log beside it (<path>.log.csv / .log.json) after each epoch.
  void run(const std::string& checkpoint_path, const ProgressFn& progress = {});

  /// One epoch: its crops (drawn from seed and epoch number, so resume reproduces them),
  /// in batches, each through step().
  EpochRecord trainEpoch(const ProgressFn& progress = {});
  /// Full-scene inference on the val scenes: (SA, FA, TP) pooled over them.
  ValidationScores validate();
  /// Writes the checkpoint (model, optimiser, options, log) atomically.
  void save(const std::string& path) const;

  const TrainingOptions& options() const;
  int epochsDone() const;
  const std::vector<EpochRecord>& log() const;
  size_t numTrainScenes() const;
  size_t numValScenes() const;
  int stepsPerEpoch() const;
  /// The model being trained (for inference and tests).
  const ReconstructionModel& model() const;

  struct Impl;

 private:
  explicit Trainer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace semfuse::nn
