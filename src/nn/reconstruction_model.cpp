#include "nn/reconstruction_model.h"

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/feature_volume.h"
#include "core/memory.h"
#include "nn/internal/fused_primal_dual.h"
#include "nn/internal/model_impl.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <thread>

namespace semfuse::nn {

namespace {

constexpr int64_t kCheckpointFormat = 1;
constexpr const char* kMagic = "semfuse-model";

torch::Tensor jsonTensor(const nlohmann::json& j) {
  const std::string s = j.dump();
  return torch::from_blob(const_cast<char*>(s.data()), {static_cast<int64_t>(s.size())}, torch::kUInt8)
      .clone();
}

nlohmann::json tensorJson(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  const auto* p = reinterpret_cast<const char*>(c.data_ptr<uint8_t>());
  return nlohmann::json::parse(std::string(p, p + c.numel()));
}

int64_t ceilTo(int64_t v, int64_t m) { return (v + m - 1) / m * m; }

torch::Tensor toTensor(const std::vector<float>& data, const core::Grid& g, int64_t channels) {
  return internal::volumeToTensor(data, g.dims.x(), g.dims.y(), g.dims.z(), channels);
}

}  // namespace

namespace internal {

std::vector<SensorTensors> sceneTensors(const SemanticFusionNetImpl& net, const core::SceneVolumes& scene) {
  const ModelConfig& c = net.config();
  std::vector<SensorTensors> out;
  for (const auto& name : c.sensors) {
    const int s = scene.findSensor(name);
    if (s < 0) throw core::ModelError("the model needs sensor '" + name + "', which the scene lacks");
    const core::SensorVolumes& v = scene.sensors[static_cast<size_t>(s)];
    SensorTensors t;
    t.data_term = toTensor(v.data_term, scene.grid, scene.labels.numLabels());
    t.count = toTensor(v.count, scene.grid, 1);
    if (c.fusion == SensorFusion::kLearned) {
      if (v.features.empty())
        throw core::ModelError("the model's confidence networks need the features of sensor '" +
                               name + "' (fuse with features)");
      t.features = toTensor(v.features, scene.grid, core::kNumFeatures);
    }
    if (!v.weight.empty()) {
      if (c.fusion == SensorFusion::kLearned)
        throw core::ModelError("hand-crafted sensor weights apply to standard-fusion models; this one is learned");
      t.weight = toTensor(v.weight, scene.grid, 1);
    }
    out.push_back(std::move(t));
  }
  return out;
}

void writeCheckpoint(const std::string& path, SemanticFusionNetImpl& net,
                     const nlohmann::json& training, torch::optim::Optimizer* optimizer,
                     const std::vector<torch::Tensor>* ema) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw core::IoError(path, "directory " + parent.string() + " does not exist");
  core::writeAtomically(path, [&](const std::string& tmp) {
    torch::serialize::OutputArchive archive;
    archive.write("magic", jsonTensor(kMagic));
    archive.write("format", torch::tensor(kCheckpointFormat));
    archive.write("config", jsonTensor(toJson(net.config())));
    archive.write("training", jsonTensor(training));
    torch::serialize::OutputArchive weights;
    net.save(weights);
    archive.write("weights", weights);
    if (optimizer) {
      torch::serialize::OutputArchive opt;
      optimizer->save(opt);
      archive.write("optimizer", opt);
    }
    if (ema && !ema->empty()) {
      torch::serialize::OutputArchive average;
      for (size_t i = 0; i < ema->size(); ++i) average.write(std::to_string(i), (*ema)[i]);
      archive.write("ema", average);
    }
    try {
      archive.save_to(tmp);
    } catch (const c10::Error& e) {
      throw core::IoError(path, std::string("cannot write checkpoint: ") + e.what_without_backtrace());
    }
  });
}

std::vector<torch::Tensor> readEma(const std::string& path, size_t count) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::serialize::InputArchive average;
    if (!archive.try_read("ema", average)) return {};
    std::vector<torch::Tensor> ema(count);
    for (size_t i = 0; i < count; ++i) average.read(std::to_string(i), ema[i]);
    return ema;
  } catch (const c10::Error& e) {
    throw core::ModelError(path + ": cannot read the weights' moving average: " + e.what_without_backtrace());
  }
}

void readOptimizerState(const std::string& path, torch::optim::Optimizer& optimizer) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::serialize::InputArchive opt;
    if (!archive.try_read("optimizer", opt))
      throw core::ModelError(path + ": checkpoint holds no optimiser state (not a training checkpoint)");
    optimizer.load(opt);
  } catch (const c10::Error& e) {
    throw core::ModelError(path + ": cannot read the optimiser state: " + e.what_without_backtrace());
  }
}

}  // namespace internal

ReconstructionModel::ReconstructionModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ReconstructionModel::ReconstructionModel(ReconstructionModel&&) noexcept = default;
ReconstructionModel& ReconstructionModel::operator=(ReconstructionModel&&) noexcept = default;
ReconstructionModel::~ReconstructionModel() = default;

ReconstructionModel ReconstructionModel::create(const ModelConfig& config, uint64_t seed) {
  torch::manual_seed(seed);
  return ReconstructionModel(std::make_unique<Impl>(config));
}

ReconstructionModel ReconstructionModel::load(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw core::ModelError(path + ": model file not found");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw core::ModelError(path + ": not a readable semfuse model (" + e.what_without_backtrace() + ")");
  }
  try {
    torch::Tensor magic, format, config, training;
    if (!archive.try_read("magic", magic) || tensorJson(magic) != kMagic)
      throw core::ModelError(path + ": not a semfuse model checkpoint");
    archive.read("format", format);
    if (format.item<int64_t>() != kCheckpointFormat)
      throw core::ModelError(path + ": checkpoint format " + std::to_string(format.item<int64_t>()) +
                             " is not supported (expected " + std::to_string(kCheckpointFormat) + ")");
    archive.read("config", config);
    archive.read("training", training);
    auto impl = std::make_unique<Impl>(modelConfigFromJson(tensorJson(config)));
    impl->training = tensorJson(training);
    torch::serialize::InputArchive weights;
    archive.read("weights", weights);
    impl->net->load(weights);
    return ReconstructionModel(std::move(impl));
  } catch (const c10::Error& e) {
    throw core::ModelError(path + ": inconsistent checkpoint (" + e.what_without_backtrace() + ")");
  } catch (const std::invalid_argument& e) {
    throw core::ModelError(path + ": " + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw core::ModelError(path + ": corrupt metadata (" + e.what() + ")");
  }
}

void ReconstructionModel::save(const std::string& path, const nlohmann::json& training) const {
  internal::writeCheckpoint(path, *impl_->net, training, nullptr);
}

const ModelConfig& ReconstructionModel::config() const { return impl_->net->config(); }
const nlohmann::json& ReconstructionModel::training() const { return impl_->training; }
int64_t ReconstructionModel::numParameters() const { return internal::countParameters(*impl_->net); }

void ReconstructionModel::useSensors(const std::vector<std::string>& sensors) {
  const ModelConfig& c = config();
  if (c.fusion == SensorFusion::kLearned) {
    std::vector<std::string> a = sensors, b = c.sensors;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) {
      std::string names;
      for (const auto& n : c.sensors) names += (names.empty() ? "" : ",") + n;
      throw core::ModelError("the model has learned confidences for exactly the sensors " + names +
                             "; it cannot be applied to other sensors");
    }
    return;
  }
  try {
    impl_->net->setStandardSensors(sensors);
  } catch (const std::invalid_argument& e) {
    throw core::ModelError(e.what());
  }
}

void ReconstructionModel::checkCompatible(const core::SceneTiles& scene, const std::string& what) const {
  const ModelConfig& c = config();
  const std::string labels = scene.labels().mismatch(c.labels);
  if (!labels.empty())
    throw core::ModelError(what + " does not have the model's classes: " + labels +
                           " (the model was trained on other classes)");
  for (const auto& name : c.sensors) {
    const int s = scene.findSensor(name);
    if (s < 0) {
      std::string have;
      for (const auto& v : scene.sensors()) have += (have.empty() ? "" : ", ") + v.name;
      throw core::ModelError(what + " lacks sensor '" + name + "' the model was trained with (has: " +
                             have + ")");
    }
    if (c.fusion == SensorFusion::kLearned && !scene.sensors()[static_cast<size_t>(s)].features)
      throw core::ModelError(what + ": sensor '" + name + "' was fused without the features the " +
                             "model's confidence network needs");
  }
  if (std::abs(scene.grid().voxel_size_m - c.voxel_size_m) > 1e-6 * c.voxel_size_m)
    std::fprintf(stderr, "warning: %s has %.4g m voxels, the model was trained at %.4g m\n",
                 what.c_str(), scene.grid().voxel_size_m, c.voxel_size_m);
}

void ReconstructionModel::checkCompatible(const core::SceneVolumes& scene, const std::string& what) const {
  checkCompatible(core::DenseSceneTiles(scene), what);
}

uint64_t ReconstructionModel::inferenceBytesPerVoxel() const {
  const ModelConfig& c = config();
  const uint64_t K = static_cast<uint64_t>(c.labels.numLabels());
  const uint64_t S = c.sensors.size();
  // Every sensor's input channels (data term, features, count), plus: with the fused kernels
  // (K ≤ 32), the solver's state (u, ū, λ, the 3K dual, f̃: ~6 K floats, coarser levels 1/8
  // each) or the encoder's and decoder's 5³ convolution temporaries, whichever is larger, the
  // fused data term and the output probabilities — 12 K floats bound the measured peak (8.8 GiB
  // for 15 M voxels and K = 12 is 11.5 K + 27 floats per voxel, docs/benchmarks.md); without
  // them, the operator-by-operator iteration's temporaries (~20 K floats) on every level.
  const uint64_t network = internal::FusedPrimalDual::supports(static_cast<int64_t>(K)) ? 12 * K : 24 * K * 8 / 7;
  return 4 * (network + S * (K + 14 + 1));
}

Reconstruction ReconstructionModel::reconstruct(const core::SceneVolumes& scene,
                                                const ReconstructOptions& options) const {
  scene.validate();
  return reconstruct(core::DenseSceneTiles(scene), options);
}

Reconstruction ReconstructionModel::reconstruct(const core::SceneTiles& scene,
                                                const ReconstructOptions& options) const {
  checkCompatible(scene, "the scene");
  auto& net = *impl_->net;
  const ModelConfig& c = config();
  const int64_t K = c.labels.numLabels(), m = c.levelMultiple();
  const bool learned = c.fusion == SensorFusion::kLearned;
  torch::InferenceMode inference;

  // The scene is padded to the level multiple with unobserved voxels (tile boxes reaching past
  // it are cut with zeros there), and boxes reach `border` voxels past its faces.
  const core::Grid& grid = scene.grid();
  const int64_t nz = grid.dims.z(), ny = grid.dims.y(), nx = grid.dims.x();
  const int64_t pz = ceilTo(nz, m), py = ceilTo(ny, m), px = ceilTo(nx, m);
  const int64_t V = grid.numVoxels();
  core::checkAllocation(static_cast<uint64_t>(V) * (4 * K + 1 + (learned ? 4 * c.sensors.size() : 0)),
                        "the reconstruction of " + grid.describe());

  // Tiles over x and y; every boundary is a multiple of m so that the coarse grids of a tile
  // coincide with the untiled scene's.
  const uint64_t budget = options.memory_budget_bytes ? options.memory_budget_bytes
                                                      : core::availableMemoryBytes() / 2;
  const uint64_t bpv = inferenceBytesPerVoxel();
  const int64_t margin = ceilTo(std::max(0, options.margin_voxels), m);
  const int64_t border = std::min(margin, ceilTo(std::max(0, options.border_voxels), m));
  const int64_t bz = pz + 2 * border;  // the height of every box
  int64_t tile = options.tile_voxels > 0 ? ceilTo(options.tile_voxels, m) : 0;
  if (tile == 0 && static_cast<uint64_t>(bz * (py + 2 * border) * (px + 2 * border)) * bpv > budget) {
    tile = m;
    while (static_cast<uint64_t>(bz) * (tile + m + 2 * margin) * (tile + m + 2 * margin) * bpv <= budget)
      tile += m;
    if (static_cast<uint64_t>(bz) * (tile + 2 * margin) * (tile + 2 * margin) * bpv > budget)
      throw std::invalid_argument("the scene is too tall for the memory budget (" +
                                  core::formatBytes(budget) + ") even in the smallest tiles");
  }
  if (tile >= std::max(px, py)) tile = 0;
  const int64_t tiles_y = tile ? (py + tile - 1) / tile : 1;
  const int64_t tiles_x = tile ? (px + tile - 1) / tile : 1;

  Reconstruction out;
  out.grid = grid;
  out.num_labels = static_cast<int>(K);
  out.tiles = static_cast<int>(tiles_x * tiles_y);
  out.tile_voxels = static_cast<int>(tile);
  out.margin_voxels = tile ? static_cast<int>(margin) : 0;
  out.border_voxels = static_cast<int>(border);
  out.probabilities.assign(static_cast<size_t>(V * K), 0.f);
  if (learned) out.confidences.assign(c.sensors.size(), std::vector<float>(static_cast<size_t>(V), 0.f));

  // The cores a tile without data produces depend only on its box's shape and where the core
  // sits in it: computed once and kept for the tiles of a row (interior, edges and corners give
  // at most three shapes per row).
  struct Response {
    std::array<int64_t, 6> shape;  // box height and width, core offset and size in y and x
    torch::Tensor probabilities;
    std::vector<torch::Tensor> confidences;
  };
  std::vector<Response> without_data;

  const size_t total = static_cast<size_t>(out.tiles) * static_cast<size_t>(c.iterations);
  size_t done = 0;
  for (int64_t ty = 0; ty < tiles_y; ++ty)
    for (int64_t tx = 0; tx < tiles_x; ++tx) {
      const int64_t y0 = tile ? ty * tile : 0, y1 = tile ? std::min(py, y0 + tile) : py;
      const int64_t x0 = tile ? tx * tile : 0, x1 = tile ? std::min(px, x0 + tile) : px;
      const int64_t by0 = std::max(-border, y0 - margin), by1 = std::min(py + border, y1 + margin);
      const int64_t bx0 = std::max(-border, x0 - margin), bx1 = std::min(px + border, x1 + margin);
      // The tile's core inside the real scene.
      const int64_t cy0 = y0 - by0, cx0 = x0 - bx0;
      const int64_t cy1 = std::min(y1, ny), cx1 = std::min(x1, nx);
      if (cy1 <= y0 || cx1 <= x0) {  // a tile of padding only
        done += static_cast<size_t>(c.iterations);
        if (options.progress) options.progress(done, total);
        continue;
      }
      const Eigen::Vector3i lo(static_cast<int>(bx0), static_cast<int>(by0), static_cast<int>(-border));
      const Eigen::Vector3i hi(static_cast<int>(bx1), static_cast<int>(by1), static_cast<int>(pz + border));
      const std::array<int64_t, 6> shape{by1 - by0, bx1 - bx0, cy0, cx0, cy1 - y0, cx1 - x0};
      const bool observed = scene.observedIn(lo, hi);
      if (!observed) ++out.tiles_without_data;
      const auto known = std::find_if(without_data.begin(), without_data.end(),
                                      [&](const Response& r) { return r.shape == shape; });
      Response computed;
      const Response* response = nullptr;
      if (!observed && known != without_data.end()) {
        response = &*known;
        done += static_cast<size_t>(c.iterations);
        if (options.progress) options.progress(done, total);
      } else {
        const auto sensors = internal::sceneTensors(net, scene.cut(lo, hi));
        std::vector<torch::Tensor> conf;
        const torch::Tensor f = net.fuse(sensors, learned ? &conf : nullptr);
        auto& pd = *net.net();
        torch::Tensor u0;
        {
          // The fused kernels run the same iteration as PrimalDualNetImpl::iterate (tested to
          // float precision) several times faster on whole scenes; they hold only the state.
          if (internal::FusedPrimalDual::supports(K)) {
            internal::FusedPrimalDual solver(pd, pd.encode(f));  // f̃ is freed once copied
            for (int64_t i = 0; i < c.iterations; ++i) {
              solver.iterate();
              if (options.progress) options.progress(++done, total);
            }
            u0 = solver.finestPrimal();
          } else {
            const std::vector<torch::Tensor> f_tilde = pd.encode(f);
            internal::PrimalDualState state = pd.initialState(f_tilde);
            for (int64_t i = 0; i < c.iterations; ++i) {
              pd.iterate(state, f_tilde);
              if (options.progress) options.progress(++done, total);
            }
            u0 = state.u[0];
          }
        }
        // Cores with the label (or nothing) fastest.
        auto core_of = [&](const torch::Tensor& t) {
          return t.slice(2, border, border + nz).slice(3, cy0, cy0 + (cy1 - y0)).slice(4, cx0, cx0 + (cx1 - x0))
              .permute({0, 2, 3, 4, 1}).contiguous();
        };
        computed = {shape, core_of(torch::softmax(pd.logits(u0), 1)), {}};
        for (const auto& cs : conf) computed.confidences.push_back(core_of(cs));
        response = &computed;
        if (!observed) {
          if (without_data.size() == 3) without_data.erase(without_data.begin());
          without_data.push_back(std::move(computed));
          response = &without_data.back();
        }
      }

      // Copy the core into the output.
      const float* src = response->probabilities.data_ptr<float>();
      const int64_t w = cx1 - x0;
      for (int64_t z = 0; z < nz; ++z)
        for (int64_t y = y0; y < cy1; ++y) {
          const float* row = src + ((z * (cy1 - y0) + (y - y0)) * w) * K;
          std::copy(row, row + w * K, out.probabilities.begin() + ((z * ny + y) * nx + x0) * K);
        }
      for (size_t s = 0; s < response->confidences.size(); ++s) {
        const float* cs = response->confidences[s].data_ptr<float>();
        for (int64_t z = 0; z < nz; ++z)
          for (int64_t y = y0; y < cy1; ++y) {
            const float* row = cs + (z * (cy1 - y0) + (y - y0)) * w;
            std::copy(row, row + w, out.confidences[s].begin() + (z * ny + y) * nx + x0);
          }
      }
    }

  out.labels = core::LabelVolume(grid);
#pragma omp parallel for schedule(static)
  for (int64_t v = 0; v < V; ++v) {
    const float* p = out.probabilities.data() + v * K;
    out.labels.labels[static_cast<size_t>(v)] = static_cast<uint8_t>(std::max_element(p, p + K) - p);
  }
  return out;
}

void setComputeThreads(int n) {
  if (n <= 0) n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
}

}  // namespace semfuse::nn
