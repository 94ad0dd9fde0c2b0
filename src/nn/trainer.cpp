#include "nn/trainer.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/feature_volume.h"
#include "core/random.h"
#include "core/timer.h"
#include "nn/internal/model_impl.h"
#include "nn/internal/training_step.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

namespace semfuse::nn {

namespace fs = std::filesystem;
using internal::SensorTensors;

namespace {

/// A training scene: its source, its ground truth as a [1, nz, ny, nx] uint8 tensor (255 =
/// unknown) and the crop anchors.
struct SceneTensors {
  TrainingScene scene;
  torch::Tensor ground_truth;    // [1, nz, ny, nx] uint8
  std::vector<int64_t> anchors;  // linear indices of its surface voxels (crop centres)
};

/// Ground-truth surface voxels (occupied with a free voxel among their 26 neighbours) of a
/// [1, D, H, W] uint8 label tensor as linear indices; the occupied voxels if there is no surface.
std::vector<int64_t> surfaceAnchors(const torch::Tensor& gt, int64_t free_label) {
  torch::NoGradGuard no_grad;
  const torch::Tensor occupied = (gt != core::kUnknownLabel) & (gt != free_label);
  const torch::Tensor free = (gt == free_label).to(torch::kFloat32).unsqueeze(0);
  const torch::Tensor near_free = torch::max_pool3d(free, 3, 1, 1).squeeze(0) > 0;
  torch::Tensor pick = occupied & near_free;
  if (!pick.any().item<bool>()) pick = occupied;
  const torch::Tensor idx = torch::nonzero(pick.flatten()).flatten().contiguous();
  return std::vector<int64_t>(idx.data_ptr<int64_t>(), idx.data_ptr<int64_t>() + idx.numel());
}

/// Labels as int64 with −1 for unknown (the loss's convention).
torch::Tensor lossLabels(const torch::Tensor& gt_uint8) {
  torch::Tensor t = gt_uint8.to(torch::kInt64);
  t.masked_fill_(t == core::kUnknownLabel, -1);
  return t;
}

/// Pads the spatial dims (the last three) of `t` at their end to `size` with `value`.
torch::Tensor padTo(const torch::Tensor& t, int64_t size, double value) {
  const int64_t n = t.dim();
  const int64_t ez = size - t.size(n - 3), ey = size - t.size(n - 2), ex = size - t.size(n - 1);
  if (ez == 0 && ey == 0 && ex == 0) return t;
  namespace F = torch::nn::functional;
  return F::pad(t, F::PadFuncOptions({0, ex, 0, ey, 0, ez}).value(value));
}

/// The sub-box [b, e) (x, y, z) of channel-last per-voxel values on `grid`.
std::vector<float> cutBox(const std::vector<float>& values, const core::Grid& grid, int channels,
                          const Eigen::Vector3i& b, const Eigen::Vector3i& e) {
  std::vector<float> out;
  out.reserve(static_cast<size_t>((e - b).prod()) * static_cast<size_t>(channels));
  for (int k = b.z(); k < e.z(); ++k)
    for (int j = b.y(); j < e.y(); ++j) {
      const float* row = &values[static_cast<size_t>(grid.index(b.x(), j, k)) * channels];
      out.insert(out.end(), row, row + static_cast<size_t>(e.x() - b.x()) * channels);
    }
  return out;
}

}  // namespace

TrainingScene TrainingScene::inMemory(core::SceneVolumes volumes, std::string name) {
  volumes.validate();
  TrainingScene t;
  t.name = std::move(name);
  t.grid = volumes.grid;
  t.labels = volumes.labels;
  t.ground_truth = volumes.ground_truth;
  for (const auto& s : volumes.sensors) t.sensors.push_back(s.name);
  auto held = std::make_shared<const core::SceneVolumes>(std::move(volumes));
  t.read = [held](const Eigen::Vector3i& b, const Eigen::Vector3i& e) {
    const int K = held->labels.numLabels();
    std::vector<core::SensorVolumes> out;
    for (const auto& s : held->sensors) {
      core::SensorVolumes v;
      v.name = s.name;
      v.data_term = cutBox(s.data_term, held->grid, K, b, e);
      v.count = cutBox(s.count, held->grid, 1, b, e);
      if (!s.features.empty()) v.features = cutBox(s.features, held->grid, core::kNumFeatures, b, e);
      out.push_back(std::move(v));
    }
    return out;
  };
  return t;
}

double TrainingOptions::learningRateAt(int epoch) const {
  if (lr_decay_every <= 0) return learning_rate;
  return learning_rate * std::pow(lr_decay, (std::max(epoch, 1) - 1) / lr_decay_every);
}

double TrainingOptions::learningRate(int epoch, int64_t step, int64_t total_steps) const {
  if (warmup_steps > 0 && step < warmup_steps)
    return learning_rate * static_cast<double>(step + 1) / warmup_steps;
  if (schedule == Schedule::kStep) return learningRateAt(epoch);
  const double span = static_cast<double>(std::max<int64_t>(1, total_steps - warmup_steps));
  const double t = std::clamp(static_cast<double>(step - warmup_steps) / span, 0.0, 1.0);
  return min_learning_rate + 0.5 * (learning_rate - min_learning_rate) * (1 + std::cos(M_PI * t));
}

namespace {

template <typename E>
E parseEnum(const std::string& s, std::initializer_list<std::pair<const char*, E>> names, const char* what) {
  std::string known;
  for (const auto& [name, value] : names) {
    if (s == name) return value;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw std::invalid_argument(std::string(what) + ": unknown value '" + s + "' (expected " + known + ")");
}

template <typename E>
std::string enumName(E v, std::initializer_list<std::pair<const char*, E>> names) {
  for (const auto& [name, value] : names)
    if (v == value) return name;
  return "?";
}

using O = TrainingOptions;
const std::initializer_list<std::pair<const char*, O::CropSampling>> kCropSamplings = {
    {"uniform", O::CropSampling::kUniform}, {"surface", O::CropSampling::kSurface}};
const std::initializer_list<std::pair<const char*, O::ClassWeighting>> kClassWeightings = {
    {"none", O::ClassWeighting::kNone}, {"inverse-sqrt", O::ClassWeighting::kInverseSqrtFrequency}};
const std::initializer_list<std::pair<const char*, O::Schedule>> kSchedules = {
    {"step", O::Schedule::kStep}, {"cosine", O::Schedule::kCosine}};

}  // namespace

std::string toString(O::CropSampling v) { return enumName(v, kCropSamplings); }
std::string toString(O::ClassWeighting v) { return enumName(v, kClassWeightings); }
std::string toString(O::Schedule v) { return enumName(v, kSchedules); }
O::CropSampling parseCropSampling(const std::string& s) { return parseEnum(s, kCropSamplings, "crop sampling"); }
O::ClassWeighting parseClassWeighting(const std::string& s) { return parseEnum(s, kClassWeightings, "class weighting"); }
O::Schedule parseSchedule(const std::string& s) { return parseEnum(s, kSchedules, "schedule"); }

nlohmann::json toJson(const TrainingOptions& o) {
  return {{"data_dir", o.data_dir},       {"cache_dir", o.cache_dir},
          {"sensors", o.sensors},         {"fusion", toString(o.fusion)},
          {"features", o.features.toString()}, {"confidence_prior", o.confidence_prior},
          {"levels", o.levels},           {"iterations", o.iterations},
          {"epochs", o.epochs},           {"crops_per_scene", o.crops_per_scene},
          {"batch", o.batch},             {"crop", o.crop},
          {"learning_rate", o.learning_rate}, {"free_weight", o.free_weight},
          {"lr_decay_every", o.lr_decay_every}, {"lr_decay", o.lr_decay},
          {"band_voxels", o.band_voxels}, {"seed", o.seed},
          {"frame_step", o.frame_step}, {"split_views", o.split_views},
          {"target", o.visible_target ? "visible" : "full"}, {"geometry_only", o.geometry_only},
          {"validate_every", o.validate_every}, {"checkpoint_every", o.checkpoint_every},
          {"init_from", o.init_from},     {"accumulate", o.accumulate},
          {"crop_sampling", toString(o.crop_sampling)}, {"class_weighting", toString(o.class_weighting)},
          {"warmup_steps", o.warmup_steps}, {"schedule", toString(o.schedule)},
          {"min_learning_rate", o.min_learning_rate}, {"ema_decay", o.ema_decay}};
}

TrainingOptions trainingOptionsFromJson(const nlohmann::json& j) {
  TrainingOptions o;
  try {
    o.data_dir = j.at("data_dir").get<std::string>();
    o.cache_dir = j.at("cache_dir").get<std::string>();
    o.sensors = j.at("sensors").get<std::vector<std::string>>();
    o.fusion = parseSensorFusion(j.at("fusion").get<std::string>());
    o.features = FeatureSelection::parse(j.at("features").get<std::string>());
    o.confidence_prior = j.value("confidence_prior", false);  // absent before the prior existed
    o.levels = j.at("levels").get<int>();
    o.iterations = j.at("iterations").get<int>();
    o.epochs = j.at("epochs").get<int>();
    o.crops_per_scene = j.at("crops_per_scene").get<int>();
    o.batch = j.at("batch").get<int>();
    o.crop = j.at("crop").get<int>();
    o.learning_rate = j.at("learning_rate").get<double>();
    o.free_weight = j.at("free_weight").get<double>();
    // Absent from checkpoints written before the schedule existed: those trained at a constant rate.
    o.lr_decay_every = j.value("lr_decay_every", 0);
    o.lr_decay = j.value("lr_decay", 0.1);
    o.band_voxels = j.at("band_voxels").get<double>();
    // Absent from checkpoints written before the paper's protocol existed: all frames, full target.
    o.frame_step = j.value("frame_step", 1);
    o.split_views = j.value("split_views", false);
    o.visible_target = j.value("target", std::string("full")) == "visible";
    o.geometry_only = j.value("geometry_only", false);
    o.seed = j.at("seed").get<uint64_t>();
    o.validate_every = j.at("validate_every").get<int>();
    o.checkpoint_every = j.at("checkpoint_every").get<int>();
    o.init_from = j.at("init_from").get<std::string>();
    // Absent from checkpoints written before these existed: the behaviour they trained with.
    o.accumulate = j.value("accumulate", 1);
    o.crop_sampling = parseCropSampling(j.value("crop_sampling", std::string("uniform")));
    o.class_weighting = parseClassWeighting(j.value("class_weighting", std::string("none")));
    o.warmup_steps = j.value("warmup_steps", 0);
    o.schedule = parseSchedule(j.value("schedule", std::string("step")));
    o.min_learning_rate = j.value("min_learning_rate", 0.0);
    o.ema_decay = j.value("ema_decay", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("training options: ") + e.what());
  }
  return o;
}

struct Trainer::Impl {
  TrainingOptions options;
  std::unique_ptr<ReconstructionModel> model;
  std::unique_ptr<torch::optim::Adam> optimizer;
  std::vector<SceneTensors> train;
  std::function<ValidationScores(const ReconstructionModel&)> validator;
  size_t num_val = 0;
  std::vector<EpochRecord> log;
  int epochs_done = 0;
  torch::Tensor class_weights;      // [K] (ClassWeighting::kInverseSqrtFrequency), else undefined
  std::vector<torch::Tensor> ema;   // averaged weights, one per parameter (ema_decay > 0)
  std::optional<double> best_score;  // checkpointScore of the best validation so far
  int best_epoch = 0;

  internal::SemanticFusionNetImpl& net() { return *model->impl().net; }
  const internal::SemanticFusionNetImpl& net() const { return *model->impl().net; }

  void load(const TrainingSceneLoader& loader) {
    const TrainingOptions& o = options;
    if (o.sensors.empty()) throw std::invalid_argument("training needs at least one sensor");
    if (o.lr_decay_every < 0 || !(o.lr_decay > 0) || o.lr_decay > 1)
      throw std::invalid_argument("training: the learning-rate decay must be in (0, 1] every >= 0 epochs");
    if (o.batch < 1 || o.crop < 4 || o.epochs < 0 || o.crops_per_scene < 1)
      throw std::invalid_argument("training: batch, crop (>= 4), epochs and crops per scene must be positive");
    TrainingScenes scenes = loader(o);
    if (scenes.train.empty()) throw std::invalid_argument(o.data_dir + ": no training scenes");
    validator = std::move(scenes.validate);
    num_val = validator ? scenes.num_val : 0;
    std::vector<TrainingScene>& train_volumes = scenes.train;

    ModelConfig config;
    config.labels = train_volumes.front().labels;
    config.fusion = o.fusion;
    config.sensors = o.sensors;
    config.features = o.features;
    if (o.confidence_prior) {
      if (o.fusion != SensorFusion::kLearned)
        throw std::invalid_argument("training: the confidence prior needs learned fusion (--features)");
      if (scenes.depth_sigma.size() != o.sensors.size())
        throw std::invalid_argument("training: the scene loader gave no depth noise for the confidence prior");
      config.depth_sigma = scenes.depth_sigma;
    }
    config.levels = o.levels;
    config.iterations = o.iterations;
    config.voxel_size_m = train_volumes.front().grid.voxel_size_m;
    config.band_voxels = o.band_voxels;
    for (size_t i = 0; i < train_volumes.size(); ++i) {
      const auto& s = train_volumes[i];
      const std::string name = s.name.empty() ? "scene " + std::to_string(i) : s.name;
      if (!s.ground_truth) throw std::invalid_argument(o.data_dir + "/" + name + ": scene has no ground truth");
      if (s.labels != config.labels)
        throw std::invalid_argument(o.data_dir + "/" + name + ": classes differ from the first scene's");
      if (std::abs(s.grid.voxel_size_m - config.voxel_size_m) > 1e-9)
        throw std::invalid_argument(o.data_dir + "/" + name + ": voxel size differs from the first scene's");
      if (s.sensors != o.sensors)
        throw std::invalid_argument(o.data_dir + "/" + name + ": the scene's sensors differ from the run's");
    }
    if (!model) model = std::make_unique<ReconstructionModel>(ReconstructionModel::create(config, o.seed));

    for (auto& scene : train_volumes) {
      SceneTensors t;
      const core::Grid& g = scene.grid;
      t.ground_truth = torch::from_blob(scene.ground_truth->labels.data(), {1, g.dims.z(), g.dims.y(), g.dims.x()},
                                        torch::kUInt8).clone();
      t.anchors = surfaceAnchors(t.ground_truth, config.labels.freeLabel());
      scene.ground_truth.reset();  // held once, as the tensor
      t.scene = std::move(scene);
      train.push_back(std::move(t));
    }
    if (o.class_weighting == TrainingOptions::ClassWeighting::kInverseSqrtFrequency) computeClassWeights();
  }

  /// Per-sensor mean and std of the confidence inputs over the observed training voxels.
  /// The sensors of a box [b, e) (x, y, z) of a scene as [1, C, d, h, w] tensors, model order.
  std::vector<SensorTensors> boxTensors(const SceneTensors& t, const Eigen::Vector3i& b,
                                        const Eigen::Vector3i& e) const {
    core::SceneVolumes box;
    box.grid.dims = e - b;
    box.grid.voxel_size_m = t.scene.grid.voxel_size_m;
    box.labels = t.scene.labels;
    box.sensors = t.scene.read(b, e);
    return internal::sceneTensors(net(), box);
  }

  /// Per-sensor mean and std of the confidence inputs over the observed training voxels, one
  /// scene at a time (sums in double precision; std with Bessel's correction).
  void computeStandardisation() {
    const size_t S = options.sensors.size();
    std::vector<torch::Tensor> sum(S), sum_sq(S);
    std::vector<int64_t> n(S, 0);
    for (const auto& scene : train) {
      const std::vector<SensorTensors> all = boxTensors(scene, Eigen::Vector3i::Zero(), scene.scene.grid.dims);
      for (size_t s = 0; s < S; ++s) {
        const torch::Tensor x = net().rawInputs(all[s]).to(torch::kFloat64);
        sum[s] = sum[s].defined() ? sum[s] + x.sum(0) : x.sum(0);
        sum_sq[s] = sum_sq[s].defined() ? sum_sq[s] + (x * x).sum(0) : (x * x).sum(0);
        n[s] += x.size(0);
      }
    }
    for (size_t s = 0; s < S; ++s) {
      if (n[s] < 2) throw std::invalid_argument("sensor '" + options.sensors[s] + "' observes no training voxel");
      const torch::Tensor mean = sum[s] / static_cast<double>(n[s]);
      const torch::Tensor var = (sum_sq[s] - static_cast<double>(n[s]) * mean * mean) / static_cast<double>(n[s] - 1);
      torch::Tensor std = var.clamp_min(0).sqrt();
      std = torch::where(std > 1e-6, std, torch::ones_like(std));
      net().setStandardisation(s, mean.to(torch::kFloat32), std.to(torch::kFloat32));
    }
  }

  void initFrom(const std::string& path) {
    ReconstructionModel pre = ReconstructionModel::load(path);
    const ModelConfig& a = pre.config();
    const ModelConfig& b = net().config();
    if (a.labels != b.labels || a.levels != b.levels)
      throw core::ModelError(path + ": its classes or levels differ from this training run's");
    torch::NoGradGuard no_grad;
    auto src = pre.impl().net->net()->named_parameters();
    for (auto& p : net().net()->named_parameters()) p.value().copy_(src[p.key()]);
  }

  void makeOptimizer() {
    if (options.accumulate < 1) throw std::invalid_argument("training: accumulate must be at least 1");
    if (!(options.ema_decay >= 0 && options.ema_decay < 1))
      throw std::invalid_argument("training: the EMA decay must be in [0, 1)");
    optimizer = std::make_unique<torch::optim::Adam>(
        net().parameters(), torch::optim::AdamOptions(options.learning_rate));
    if (options.ema_decay > 0 && ema.empty())
      for (const auto& p : net().parameters()) ema.push_back(p.detach().clone());
  }

  /// w_l ∝ f_l^−½ over the occupied training voxels, frequency-weighted mean 1; free weight 1
  /// (unused by L_s); classes absent from the training scenes weigh 0.
  void computeClassWeights() {
    const int64_t K = net().config().labels.numLabels();
    torch::Tensor counts = torch::zeros({K}, torch::kFloat64);
    for (const auto& scene : train) {
      const torch::Tensor g = scene.ground_truth.flatten().to(torch::kInt64);
      counts += torch::bincount(g.masked_select(g < K), {}, K).to(torch::kFloat64);
    }
    torch::Tensor f = counts.slice(0, 0, K - 1);
    f = f / f.sum().clamp_min(1);
    torch::Tensor w = torch::where(f > 0, f.rsqrt(), torch::zeros_like(f));
    w = w / (f * w).sum().clamp_min(1e-12);
    class_weights = torch::cat({w, torch::ones({1}, torch::kFloat64)}).to(torch::kFloat32);
  }

  /// After an optimiser step: ema ← d·ema + (1 − d)·weights.
  void updateEma() {
    if (ema.empty()) return;
    torch::NoGradGuard no_grad;
    const auto params = net().parameters();
    for (size_t i = 0; i < params.size(); ++i)
      ema[i].mul_(options.ema_decay).add_(params[i].detach(), 1 - options.ema_decay);
  }

  /// Runs `f` with the averaged weights in place of the trained ones (when there are any).
  template <typename F>
  auto withEmaWeights(F&& f) {
    if (ema.empty()) return f();
    torch::NoGradGuard no_grad;
    auto params = net().parameters();
    std::vector<torch::Tensor> trained;
    for (size_t i = 0; i < params.size(); ++i) trained.push_back(params[i].detach().clone()), params[i].copy_(ema[i]);
    struct Restore {
      std::vector<torch::Tensor>& params;
      std::vector<torch::Tensor>& trained;
      ~Restore() {
        torch::NoGradGuard guard;
        for (size_t i = 0; i < params.size(); ++i) params[i].copy_(trained[i]);
      }
    } restore{params, trained};
    return f();
  }

  int64_t cropSize() const {
    const int64_t m = net().config().levelMultiple();
    return (options.crop + m - 1) / m * m;
  }

  /// Optimiser steps per epoch; each takes batch × accumulate crops.
  int stepsPerEpoch() const {
    const size_t crops = train.size() * static_cast<size_t>(options.crops_per_scene);
    const size_t per_step = static_cast<size_t>(options.batch) * static_cast<size_t>(options.accumulate);
    return static_cast<int>((crops + per_step - 1) / per_step);
  }

  /// A random crop of one scene with a random rotation k·90° about z and flips along x and y,
  /// the same for every input and the ground truth. Surface sampling: the crop holds a surface
  /// voxel drawn uniformly, at a uniform position in the crop (clamped to the scene). Uniform
  /// sampling: anywhere, retrying crops that are mostly unknown.
  void sampleCrop(const SceneTensors& scene, std::mt19937_64& rng, std::vector<std::vector<torch::Tensor>>& parts,
                  std::vector<torch::Tensor>& gts) {
    const int64_t c = cropSize();
    const auto& gt = scene.ground_truth;  // [1, D, H, W]; sizes below are the scene's
    std::array<int64_t, 3> b{};
    const bool surface = options.crop_sampling == TrainingOptions::CropSampling::kSurface && !scene.anchors.empty();
    if (surface) {
      int64_t v = scene.anchors[rng() % scene.anchors.size()];
      std::array<int64_t, 3> at{};  // z, y, x of the anchor
      for (int d = 2; d >= 0; --d) at[d] = v % gt.size(d + 1), v /= gt.size(d + 1);
      for (int d = 0; d < 3; ++d) {
        const int64_t lo = std::max<int64_t>(0, at[d] - (c - 1)), hi = std::min<int64_t>(gt.size(d + 1) - c, at[d]);
        b[d] = hi > lo ? lo + static_cast<int64_t>(rng() % static_cast<uint64_t>(hi - lo + 1)) : std::max<int64_t>(0, lo);
      }
    }
    for (int attempt = 0; attempt < 20 && !surface; ++attempt) {
      for (int d = 0; d < 3; ++d) {
        const int64_t range = gt.size(d + 1) - c;
        b[d] = range > 0 ? static_cast<int64_t>(rng() % static_cast<uint64_t>(range + 1)) : 0;
      }
      const torch::Tensor g = gt.slice(1, b[0], b[0] + c).slice(2, b[1], b[1] + c).slice(3, b[2], b[2] + c);
      // Voxels beyond a scene smaller than the crop are padded unknown: count them as such.
      const double known = (g != core::kUnknownLabel).sum().item<double>() / static_cast<double>(c * c * c);
      if (known >= 0.1) break;
    }
    const int k = static_cast<int>(rng() % 4);
    const bool flip_x = rng() & 1, flip_y = rng() & 1;
    // The box inside the scene (a scene smaller than the crop is padded at its end).
    const Eigen::Vector3i lo(static_cast<int>(b[2]), static_cast<int>(b[1]), static_cast<int>(b[0]));
    const Eigen::Vector3i hi = (lo + Eigen::Vector3i::Constant(static_cast<int>(c))).cwiseMin(scene.scene.grid.dims);
    auto augment = [&](torch::Tensor t, int64_t first_spatial, double pad) {
      // spatial dims: first_spatial = z, +1 = y, +2 = x
      t = padTo(t, c, pad);
      if (k) t = torch::rot90(t, k, {first_spatial + 1, first_spatial + 2});
      if (flip_x) t = t.flip({first_spatial + 2});
      if (flip_y) t = t.flip({first_spatial + 1});
      return t.contiguous();
    };
    const std::vector<SensorTensors> box = boxTensors(scene, lo, hi);
    for (size_t s = 0; s < box.size(); ++s) {
      const auto& st = box[s];
      parts[s * 3 + 0].push_back(augment(st.data_term, 2, 0));
      parts[s * 3 + 1].push_back(augment(st.count, 2, 0));
      if (st.features.defined()) parts[s * 3 + 2].push_back(augment(st.features, 2, 0));
    }
    const torch::Tensor gt_box = gt.slice(1, lo.z(), hi.z()).slice(2, lo.y(), hi.y()).slice(3, lo.x(), hi.x());
    gts.push_back(augment(lossLabels(gt_box), 1, -1));
  }

  EpochRecord trainEpoch(const ProgressFn& progress) {
    const core::Stopwatch clock;
    const int epoch = epochs_done + 1;
    // Crops depend only on (seed, epoch): a resumed run draws exactly the same ones.
    std::mt19937_64 rng(core::mixSeed(options.seed ^ core::mixSeed(static_cast<uint64_t>(epoch))));
    std::vector<size_t> order;
    for (int r = 0; r < options.crops_per_scene; ++r)
      for (size_t i = 0; i < train.size(); ++i) order.push_back(i);
    std::shuffle(order.begin(), order.end(), rng);
    const size_t B = static_cast<size_t>(options.batch);
    const size_t per_step = B * static_cast<size_t>(options.accumulate);
    while (order.size() % per_step) order.push_back(static_cast<size_t>(rng() % train.size()));

    EpochRecord rec;
    rec.epoch = epoch;
    const int64_t steps_total = static_cast<int64_t>(stepsPerEpoch()) * options.epochs;
    for (size_t first = 0; first < order.size(); first += per_step) {
      const int64_t step = static_cast<int64_t>(epochs_done) * stepsPerEpoch() + rec.steps;
      rec.learning_rate = options.learningRate(epoch, step, steps_total);
      for (auto& group : optimizer->param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(rec.learning_rate);
      const size_t S = options.sensors.size();
      std::vector<internal::TrainingBatch> batches;
      for (size_t start = first; start < first + per_step; start += B) {
        std::vector<std::vector<torch::Tensor>> parts(S * 3);
        std::vector<torch::Tensor> gts;
        for (size_t i = start; i < start + B; ++i) sampleCrop(train[order[i]], rng, parts, gts);
        internal::TrainingBatch batch;
        for (size_t s = 0; s < S; ++s) {
          SensorTensors t;
          t.data_term = torch::cat(parts[s * 3], 0);
          t.count = torch::cat(parts[s * 3 + 1], 0);
          if (!parts[s * 3 + 2].empty()) t.features = torch::cat(parts[s * 3 + 2], 0);
          batch.sensors.push_back(std::move(t));
        }
        batch.ground_truth = torch::cat(gts, 0);
        batches.push_back(std::move(batch));
      }
      const StepLosses l = internal::trainingStep(net(), *optimizer, batches, options.free_weight, class_weights);
      updateEma();
      rec.mean.loss += l.loss;
      rec.mean.semantic += l.semantic;
      rec.mean.free += l.free;
      ++rec.steps;
      if (progress) {
        TrainingProgress p;
        p.epoch = epoch;
        p.epochs = options.epochs;
        p.step = static_cast<int64_t>(epochs_done) * stepsPerEpoch() + rec.steps;
        p.total_steps = steps_total;
        p.last = l;
        p.stage = "train";
        progress(p);
      }
    }
    rec.mean.loss /= rec.steps;
    rec.mean.semantic /= rec.steps;
    rec.mean.free /= rec.steps;
    rec.seconds = clock.seconds();
    ++epochs_done;
    return rec;
  }

  nlohmann::json trainingRecord() const {
    nlohmann::json entries = nlohmann::json::array();
    for (const auto& r : log) {
      nlohmann::json e = {{"epoch", r.epoch}, {"steps", r.steps}, {"loss", r.mean.loss},
                          {"loss_semantic", r.mean.semantic}, {"loss_free", r.mean.free},
                          {"seconds", r.seconds}, {"lr", r.learning_rate}};
      if (r.val_sa) e["val_sa"] = *r.val_sa, e["val_fa"] = *r.val_fa, e["val_tp"] = *r.val_tp;
      entries.push_back(e);
    }
    nlohmann::json record = {{"options", toJson(options)}, {"epochs_done", epochs_done},
                              {"seed", options.seed},      {"train_scenes", train.size()},
                              {"val_scenes", num_val},     {"log", entries}};
    if (best_score) {
      record["best"] = {{"score", *best_score}, {"epoch", best_epoch}};
      for (const auto& r : log)
        if (r.epoch == best_epoch && r.val_sa) record["best"]["val_sa"] = *r.val_sa, record["best"]["val_fa"] = *r.val_fa;
    }
    return record;
  }

  void writeLogs(const std::string& checkpoint) const {
    std::ostringstream csv;
    csv << "epoch,steps,loss,loss_semantic,loss_free,seconds,val_sa,val_fa,val_tp,lr\n";
    for (const auto& r : log) {
      csv << r.epoch << ',' << r.steps << ',' << r.mean.loss << ',' << r.mean.semantic << ','
          << r.mean.free << ',' << r.seconds << ',';
      if (r.val_sa) csv << *r.val_sa << ',' << *r.val_fa << ',' << *r.val_tp;
      else csv << ",,";
      csv << ',' << r.learning_rate << '\n';
    }
    core::writeTextFile(checkpoint + ".log.csv", csv.str());
    core::writeTextFile(checkpoint + ".log.json", trainingRecord().dump(2) + "\n");
  }
};

double checkpointScore(const ValidationScores& scores) { return 0.5 * (scores[0] + scores[1]); }

std::string bestCheckpointPath(const std::string& checkpoint) {
  const std::string ext = ".pt";
  const bool pt = checkpoint.size() > ext.size() && checkpoint.compare(checkpoint.size() - ext.size(), ext.size(), ext) == 0;
  return (pt ? checkpoint.substr(0, checkpoint.size() - ext.size()) : checkpoint) + ".best.pt";
}

Trainer::Trainer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Trainer::Trainer(Trainer&&) noexcept = default;
Trainer::~Trainer() = default;

Trainer::Trainer(const TrainingOptions& options, const TrainingSceneLoader& load)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->load(load);
  if (options.fusion == SensorFusion::kLearned) impl_->computeStandardisation();
  if (!options.init_from.empty()) impl_->initFrom(options.init_from);
  impl_->makeOptimizer();
}

namespace {

// The training record of a checkpoint that save() wrote; a model without one is an error.
const nlohmann::json& trainingRecordOf(const ReconstructionModel& model, const std::string& checkpoint) {
  const nlohmann::json& rec = model.training();
  if (!rec.is_object() || !rec.contains("options"))
    throw core::ModelError(checkpoint + ": not a training checkpoint (no training record)");
  return rec;
}

}  // namespace

Trainer::SavedProgress Trainer::savedProgress(const std::string& checkpoint) {
  const ReconstructionModel model = ReconstructionModel::load(checkpoint);
  const nlohmann::json& rec = trainingRecordOf(model, checkpoint);
  try {
    return {rec.at("epochs_done").get<int>(), trainingOptionsFromJson(rec.at("options")).epochs};
  } catch (const std::exception& e) {
    throw core::ModelError(checkpoint + ": corrupt training record (" + e.what() + ")");
  }
}

Trainer Trainer::resume(const std::string& checkpoint, int epochs, const TrainingSceneLoader& load) {
  ReconstructionModel model = ReconstructionModel::load(checkpoint);
  const nlohmann::json& rec = trainingRecordOf(model, checkpoint);
  auto impl = std::make_unique<Impl>();
  try {
    impl->options = trainingOptionsFromJson(rec.at("options"));
    impl->epochs_done = rec.at("epochs_done").get<int>();
    for (const auto& e : rec.at("log")) {
      EpochRecord r;
      r.epoch = e.at("epoch").get<int>();
      r.steps = e.at("steps").get<int>();
      r.mean = {e.at("loss").get<double>(), e.at("loss_semantic").get<double>(), e.at("loss_free").get<double>()};
      r.seconds = e.at("seconds").get<double>();
      r.learning_rate = e.value("lr", 0.0);
      if (e.contains("val_sa"))
        r.val_sa = e["val_sa"].get<double>(), r.val_fa = e["val_fa"].get<double>(), r.val_tp = e["val_tp"].get<double>();
      impl->log.push_back(r);
    }
    if (rec.contains("best")) {
      // From the logged validation of the best epoch, not a stored score: a run begun when SA
      // alone picked the best checkpoint keeps that checkpoint, and later validations have to
      // beat its (SA + FA) / 2.
      impl->best_epoch = rec["best"].at("epoch").get<int>();
      for (const auto& r : impl->log)
        if (r.epoch == impl->best_epoch && r.val_sa) impl->best_score = checkpointScore({*r.val_sa, *r.val_fa, *r.val_tp});
      if (!impl->best_score) throw std::runtime_error("no validation logged for the best epoch " + std::to_string(impl->best_epoch));
    }
  } catch (const std::exception& e) {
    throw core::ModelError(checkpoint + ": corrupt training record (" + e.what() + ")");
  }
  if (epochs > 0) impl->options.epochs = epochs;
  impl->model = std::make_unique<ReconstructionModel>(std::move(model));
  impl->load(load);  // reuses the loaded model; standardisation comes from the checkpoint
  impl->makeOptimizer();
  internal::readOptimizerState(checkpoint, *impl->optimizer);
  if (impl->options.ema_decay > 0) {
    std::vector<torch::Tensor> ema = internal::readEma(checkpoint, impl->ema.size());
    if (!ema.empty()) impl->ema = std::move(ema);
  }
  return Trainer(std::move(impl));
}

void Trainer::run(const std::string& checkpoint_path, const ProgressFn& progress) {
  Impl& m = *impl_;
  while (m.epochs_done < m.options.epochs) {
    EpochRecord rec = m.trainEpoch(progress);
    const bool last = m.epochs_done == m.options.epochs;
    if (m.validator && m.num_val > 0 && m.options.validate_every > 0 &&
        (m.epochs_done % m.options.validate_every == 0 || last)) {
      if (progress) {
        TrainingProgress p;
        p.epoch = rec.epoch;
        p.epochs = m.options.epochs;
        p.stage = "validate";
        progress(p);
      }
      const ValidationScores v = m.withEmaWeights([&] { return m.validator(*m.model); });
      rec.val_sa = v[0], rec.val_fa = v[1], rec.val_tp = v[2];
      if (!m.best_score || checkpointScore(v) > *m.best_score) {
        m.best_score = checkpointScore(v);
        m.best_epoch = rec.epoch;
        m.log.push_back(rec);  // the best model's record ends with its own epoch
        m.withEmaWeights([&] {
          internal::writeCheckpoint(bestCheckpointPath(checkpoint_path), m.net(), m.trainingRecord(), nullptr);
        });
        m.log.pop_back();
      }
    }
    m.log.push_back(rec);
    if (last || (m.options.checkpoint_every > 0 && m.epochs_done % m.options.checkpoint_every == 0)) {
      save(checkpoint_path);
      m.writeLogs(checkpoint_path);
    }
  }
}

EpochRecord Trainer::trainEpoch(const ProgressFn& progress) {
  EpochRecord r = impl_->trainEpoch(progress);
  impl_->log.push_back(r);
  return r;
}

ValidationScores Trainer::validate() {
  if (!impl_->validator) throw std::logic_error("Trainer::validate: the run has no validation scenes");
  return impl_->validator(*impl_->model);
}

void Trainer::save(const std::string& path) const {
  internal::writeCheckpoint(path, impl_->net(), impl_->trainingRecord(), impl_->optimizer.get(), &impl_->ema);
}

const TrainingOptions& Trainer::options() const { return impl_->options; }
int Trainer::epochsDone() const { return impl_->epochs_done; }
const std::vector<EpochRecord>& Trainer::log() const { return impl_->log; }
size_t Trainer::numTrainScenes() const { return impl_->train.size(); }
size_t Trainer::numValScenes() const { return impl_->num_val; }
int Trainer::stepsPerEpoch() const { return impl_->stepsPerEpoch(); }
const ReconstructionModel& Trainer::model() const { return *impl_->model; }

}  // namespace semfuse::nn
