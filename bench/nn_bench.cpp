// The reconstruction network's costs, each against a floor measured in the same run:
//   bench_nn --train-step [--repeats 3]
//       one training step (batch 4, K = 12, 24³ crops, 3 levels × 50 iterations, checkpoint
//       segment 10 as SemanticFusionNet sets it) through internal::trainingStep with Adam.
//   bench_nn --inference [--voxels N | --dims X,Y,Z] [--iterations 50] [--tile T] [--margin M]
//            [--budget-gib G]
//       whole-scene inference of a standard model through ReconstructionModel::reconstruct
//       (default 320×240×196 = 15.1 M voxels, ~30 % observed, random data term).
//   bench_nn --margin-curve MODEL DATASET_DIR [--tile 32] [--margins 0,4,8,12,16,24,32]
//       untiled vs tiled inference of a trained model on a fused dataset: the fraction of labels
//       equal to the untiled result per tile margin (the curve behind nn::kDefaultTileMargin).
//   bench_nn --iteration [--voxels N | --dims X,Y,Z] [--repeats 5]
//       one multi-level primal-dual iteration (3 levels, K = 12): the fused inference kernels
//       (FusedPrimalDual, what reconstruct runs) against the operator-by-operator iteration
//       (PrimalDualNetImpl::iterate, what training differentiates) on the same volume.
//   bench_nn --confidence [--voxels N]
//       the learned-fusion confidence networks (13 features → 100 → 50 → 20 → 10 → 1) on every
//       observed voxel of one sensor: time per million observed voxels, against the MLP's FLOPs
//       at the matrix-product throughput LibTorch reaches here (measured in the same run).
//   bench_nn --conv [--conv-dim 48]
//       the floor's conv3d throughput only, on [4, C, D³].
// Common: --threads N (LibTorch intra-op threads, default 2), --conv-reps N (default 3).
//
// The floor of --train-step and --inference is the FLOP count of the network's convolutions
// divided by the conv3d throughput LibTorch reaches on this machine, measured first in the same
// process on large convolutions ([4, C, 48³]) of the same kernels (5³ 12→12, 2³ 12→36 and
// 36→12); --train-step also measures them on its own [4, C, 24³] and takes the faster per kernel.
// The floor of --margin-curve is the untiled run. Everything outside the convolutions (the element-wise
// primal-dual updates, the projection, pooling, up-sampling, softmax, copies) is above the floor.
#include "core/palette.h"
#include "core/memory.h"
#include "io/dataset_reader.h"
#include "nn/internal/fused_primal_dual.h"
#include "nn/internal/semantic_fusion_net.h"
#include "nn/internal/training_step.h"
#include "nn/reconstruction_model.h"
#include "pipeline/model_input.h"

#include <sys/resource.h>
#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace semfuse;
namespace F = torch::nn::functional;

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Median wall time of `repeats` calls of `f` after one warm-up call (first touch of
/// temporaries, oneDNN primitive creation).
double medianSeconds(int repeats, const std::function<void()>& f) {
  f();
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds(t0, Clock::now()));
  }
  return median(t);
}

double peakRssGiB() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return double(r.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB on Linux
}

std::string loadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::vector<int> parseInts(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stoi(item));
  return v;
}

// --- the floor: conv3d throughput ------------------------------------------------------------

/// GFLOP/s of the three kernel shapes the network uses.
struct ConvThroughput {
  double enc5 = 0;  ///< conv5³ K→K, padding 2 (R_ℓ, R′)
  double reg2 = 0;  ///< conv2³ K→3K, valid on a pre-padded input (W1, W2)
  double adj2 = 0;  ///< conv2³ 3K→K (W1ᵀ, W2ᵀ as flipped-kernel convolutions)
};

/// FLOPs (2 per multiply-add) of a convolution producing `out_voxels` voxels.
double convFlops(int64_t cin, int64_t cout, int64_t k, double out_voxels) {
  return 2.0 * double(cin) * double(cout) * double(k * k * k) * out_voxels;
}

/// One conv3d on [N, cin, D³] → [N, cout, D³] as the network calls it (F::conv3d on a plain
/// contiguous tensor, so oneDNN's layout reorders are included), median of `reps` after a warm-up.
double measureConv(int64_t N, int64_t D, int64_t cin, int64_t cout, int64_t k, int reps) {
  const int64_t pad = k == 5 ? 2 : 0;
  const int64_t in_d = k == 5 ? D : D + 1;  // 2³: pre-padded by one so that the output is D³
  const torch::Tensor x = torch::rand({N, cin, in_d, in_d, in_d}) * 2 - 1;
  const torch::Tensor w = torch::randn({cout, cin, k, k, k}) * 0.01;
  const torch::Tensor b = k == 5 ? torch::zeros({cout}) : torch::Tensor();
  auto run = [&] {
    const auto t0 = Clock::now();
    const torch::Tensor y = F::conv3d(x, w, F::Conv3dFuncOptions().bias(b).padding(pad));
    const double s = seconds(t0, Clock::now());
    if (y.size(2) != D) throw std::logic_error("measureConv: unexpected output size");
    return s;
  };
  run();  // warm-up: oneDNN primitive creation, first-touch of the output
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) t.push_back(run());
  return convFlops(cin, cout, k, double(N * D * D * D)) / median(t) / 1e9;
}

ConvThroughput measureThroughput(int64_t K, int reps, int64_t N, int64_t D) {
  torch::InferenceMode guard;
  ConvThroughput t;
  t.enc5 = measureConv(N, D, K, K, 5, reps);
  t.reg2 = measureConv(N, D, K, 3 * K, 2, reps);
  t.adj2 = measureConv(N, D, 3 * K, K, 2, reps);
  std::printf("conv3d on [%ld, C, %ld^3], median of %d after a warm-up: 5^3 %ld->%ld %.1f, "
              "2^3 %ld->%ld %.1f, 2^3 %ld->%ld %.1f GFLOP/s\n",
              long(N), long(D), reps, long(K), long(K), t.enc5, long(K), long(3 * K), t.reg2,
              long(3 * K), long(K), t.adj2);
  return t;
}

/// Per kernel, the faster of two measurements (the floor must not exceed what LibTorch can do).
ConvThroughput fastest(const ConvThroughput& a, const ConvThroughput& b) {
  return {std::max(a.enc5, b.enc5), std::max(a.reg2, b.reg2), std::max(a.adj2, b.adj2)};
}

/// Convolution FLOPs of the network, split by kernel: the 5³ encoders/decoder and the 2³
/// regulariser (half of it K→3K: W1, W2; half 3K→K: W1ᵀ, W2ᵀ, which have equal counts).
struct NetFlops {
  double enc5 = 0;
  double reg2 = 0;
  double total() const { return enc5 + reg2; }
  /// Seconds at the measured throughput of each kernel.
  double floorSeconds(const ConvThroughput& t) const {
    return enc5 / (t.enc5 * 1e9) + 0.5 * reg2 / (t.reg2 * 1e9) + 0.5 * reg2 / (t.adj2 * 1e9);
  }
  /// The throughput the floor amounts to over all convolutions.
  double effectiveGflops(const ConvThroughput& t) const { return total() / floorSeconds(t) / 1e9; }
  NetFlops& operator+=(const NetFlops& o) {
    enc5 += o.enc5;
    reg2 += o.reg2;
    return *this;
  }
};

/// One forward pass on a batch of `batch` × (d, h, w) (multiples of 2^(L−1)): encoders R_ℓ
/// (3 conv5³ on level ℓ's grid), decoder R′ (3 conv5³ on the finest grid) and, per iteration and
/// level, W1 and W1ᵀ on level ℓ's grid plus W2 and W2ᵀ on level ℓ+1's grid (ℓ < L−1).
NetFlops forwardFlops(int64_t batch, int64_t d, int64_t h, int64_t w, int64_t K, int64_t L,
                      int64_t iterations) {
  std::vector<double> voxels;
  for (int64_t l = 0; l < L; ++l)
    voxels.push_back(double(batch) * double(d >> l) * double(h >> l) * double(w >> l));
  NetFlops f;
  for (int64_t l = 0; l < L; ++l) f.enc5 += 3 * convFlops(K, K, 5, voxels[l]);
  f.enc5 += 3 * convFlops(K, K, 5, voxels[0]);
  double per_iteration = 0;
  for (int64_t l = 0; l < L; ++l) {
    per_iteration += 2 * convFlops(K, 3 * K, 2, voxels[l]);                  // W1, W1ᵀ
    if (l + 1 < L) per_iteration += 2 * convFlops(K, 3 * K, 2, voxels[l + 1]);  // W2, W2ᵀ
  }
  f.reg2 = double(iterations) * per_iteration;
  return f;
}

int64_t ceilTo(int64_t v, int64_t m) { return (v + m - 1) / m * m; }

/// The FLOPs reconstruct() spends on a scene: one forward per tile on the tile's core plus its
/// margin (clipped to the padded scene), the tiling replicated from reconstruction_model.cpp.
NetFlops inferenceFlops(const core::Grid& g, const nn::Reconstruction& r, const nn::ModelConfig& c) {
  const int64_t m = c.levelMultiple(), K = c.labels.numLabels();
  const int64_t pz = ceilTo(g.dims.z(), m), py = ceilTo(g.dims.y(), m), px = ceilTo(g.dims.x(), m);
  const int64_t tile = r.tile_voxels, margin = r.margin_voxels;
  if (tile == 0) return forwardFlops(1, pz, py, px, K, c.levels, c.iterations);
  NetFlops f;
  for (int64_t y0 = 0; y0 < py; y0 += tile)
    for (int64_t x0 = 0; x0 < px; x0 += tile) {
      const int64_t y1 = std::min(py, y0 + tile), x1 = std::min(px, x0 + tile);
      const int64_t hy = std::min(py, y1 + margin) - std::max<int64_t>(0, y0 - margin);
      const int64_t hx = std::min(px, x1 + margin) - std::max<int64_t>(0, x0 - margin);
      f += forwardFlops(1, pz, hy, hx, K, c.levels, c.iterations);
    }
  return f;
}

nn::ModelConfig standardConfig() {
  nn::ModelConfig c;
  c.labels.classes = core::sscnetClasses();  // 11 classes + free space: K = 12
  c.fusion = nn::SensorFusion::kStandard;
  c.sensors = {"kinect"};
  return c;
}

// --- --train-step --------------------------------------------------------------------------------

int trainStep(int repeats, int conv_reps) {
  const nn::ModelConfig config = standardConfig();
  const int64_t N = 4, D = 24, K = config.labels.numLabels();
  torch::manual_seed(0);
  nn::internal::SemanticFusionNet net(config);
  std::printf("training step: batch %ld x K=%ld x %ld^3, %d levels x %d iterations, "
              "checkpoint_segment %ld, %d threads, load %s\n",
              long(N), long(K), long(D), config.levels, config.iterations,
              long(net->net()->options().checkpoint_segment()), torch::get_num_threads(), loadAverage().c_str());
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(1e-3));
  nn::internal::TrainingBatch batch;
  nn::internal::SensorTensors s;
  s.data_term = torch::rand({N, K, D, D, D}) * 2 - 1;
  s.count = torch::ones({N, 1, D, D, D});
  batch.sensors.push_back(s);
  batch.ground_truth = torch::randint(K, {N, D, D, D}, torch::kLong);
  const double rss_before = peakRssGiB();

  // What semfuse train runs: the fused kernels with their hand-written reverse pass.
  auto fused_step = [&] { return nn::internal::trainingStep(*net, optimizer, {batch}, 1.0).loss; };
  // The peer: the same step differentiating the operator-by-operator iteration
  // (PrimalDualNetImpl::solve, checkpointed likewise).
  auto operator_step = [&] {
    optimizer.zero_grad();
    auto& pd = *net->net();
    const torch::Tensor logits = pd.logits(pd.solve(net->fuse(batch.sensors)).u[0]);
    const torch::Tensor loss = nn::internal::semanticLoss(logits, batch.ground_truth, config.labels.freeLabel(), 1.0);
    loss.backward();
    optimizer.step();
    return loss.item<double>();
  };
  auto timed = [](const auto& step) {
    const auto t0 = Clock::now();
    step();
    return seconds(t0, Clock::now());
  };
  // Forward once, backward twice that (input and weight gradients), plus the recomputation of
  // every checkpointed segment but the last (which the forward pass keeps).
  const NetFlops fwd = forwardFlops(N, D, D, D, K, config.levels, config.iterations);
  const int64_t iterations = config.iterations, segment = std::max<int64_t>(1, net->net()->options().checkpoint_segment());
  const int64_t recomputed = iterations > 0 ? (iterations - 1) / segment * segment : 0;
  NetFlops step;
  step.enc5 = 3 * fwd.enc5;
  step.reg2 = (3 + double(recomputed) / double(std::max<int64_t>(iterations, 1))) * fwd.reg2;

  // Rounds of floor, fused step and operator step back to back, each ratio taken within its
  // round: the machine's speed drifts (a shared VM host) more than the figures differ.
  std::printf("  warm-up: fused %.3f s, operators %.3f s\n", timed(fused_step), timed(operator_step));
  std::vector<double> fused, operators, floors, fused_ratio, operator_ratio;
  for (int r = 0; r < repeats; ++r) {
    // The large convolution, and the step's own finest-level shape (smaller tensors can run
    // faster: they stay in cache and below the allocator's mmap threshold); the floor takes the
    // faster per kernel.
    const ConvThroughput thr = fastest(measureThroughput(K, conv_reps, 4, 48), measureThroughput(K, conv_reps, N, D));
    floors.push_back(step.floorSeconds(thr));
    fused.push_back(timed(fused_step));
    operators.push_back(timed(operator_step));
    fused_ratio.push_back(fused.back() / floors.back());
    operator_ratio.push_back(operators.back() / floors.back());
    std::printf("  round %d: floor %.3f s (%.1f GFLOP/s weighted), fused %.3f s (%.2fx), operators %.3f s (%.2fx)\n",
                r + 1, floors.back(), step.effectiveGflops(thr), fused.back(), fused_ratio.back(), operators.back(),
                operator_ratio.back());
  }
  std::printf("conv FLOP per step                   %8.1f GFLOP  (5^3: %.1f, 2^3: %.1f)\n",
              step.total() / 1e9, step.enc5 / 1e9, step.reg2 / 1e9);
  std::printf("medians of %d rounds:\n", repeats);
  std::printf("floor (conv FLOP / throughput)       %8.3f s\n", median(floors));
  std::printf("fused step                           %8.3f s\n", median(fused));
  std::printf("operator-path step                   %8.3f s   (%.2fx the fused step)\n", median(operators),
              median(operators) / median(fused));
  std::printf("ratio fused step / floor             %8.2fx\n", median(fused_ratio));
  std::printf("ratio operator step / floor          %8.2fx\n", median(operator_ratio));
  std::printf("peak RSS                             %8.2f GiB  (%.2f GiB before the first step)\n",
              peakRssGiB(), rss_before);
  std::printf("load average at the end: %s\n", loadAverage().c_str());
  return 0;
}

// --- --iteration -----------------------------------------------------------------------------

int iteration(std::array<int, 3> dims, int repeats, int conv_reps) {
  const nn::ModelConfig config = standardConfig();
  const int64_t K = config.labels.numLabels(), L = config.levels, m = config.levelMultiple();
  const int64_t nz = ceilTo(dims[2], m), ny = ceilTo(dims[1], m), nx = ceilTo(dims[0], m);
  std::printf("iteration: %ld x %ld x %ld = %.2f M voxels, K=%ld, %ld levels, %d threads, load %s\n",
              long(nx), long(ny), long(nz), double(nx * ny * nz) / 1e6, long(K), long(L),
              torch::get_num_threads(), loadAverage().c_str());
  const ConvThroughput thr = measureThroughput(K, conv_reps, 4, 48);
  torch::InferenceMode guard;
  torch::manual_seed(0);
  nn::internal::PrimalDualNet net(nn::internal::PrimalDualNetOptions(K).levels(L));
  for (int64_t l = 0; l < L; ++l) {  // trained-like magnitudes, so that clip and projection act
    net->level(l)->w1.normal_(0.0, 0.1);
    if (net->level(l)->w2.defined()) net->level(l)->w2.normal_(0.0, 0.1);
  }
  const std::vector<torch::Tensor> f_tilde = net->encode(torch::rand({1, K, nz, ny, nx}) * 2 - 1);

  double t_ops = 0, t_fused = 0, t_setup = 0;
  {
    nn::internal::PrimalDualState state = net->initialState(f_tilde);
    t_ops = medianSeconds(repeats, [&] { net->iterate(state, f_tilde); });
  }
  const double rss_ops = peakRssGiB();
  {
    const auto t0 = Clock::now();
    nn::internal::FusedPrimalDual fused(*net, f_tilde);
    t_setup = seconds(t0, Clock::now());
    t_fused = medianSeconds(repeats, [&] { fused.iterate(); });
  }
  const NetFlops one = forwardFlops(1, nz, ny, nx, K, L, 1);
  NetFlops reg;
  reg.reg2 = one.reg2;
  const double floor = reg.floorSeconds(thr);
  std::printf("operator iteration (median of %d)    %8.3f s\n", repeats, t_ops);
  std::printf("fused iteration (median of %d)       %8.3f s   (setup %.3f s, once per solve)\n", repeats,
              t_fused, t_setup);
  std::printf("ratio operators / fused              %8.2fx\n", t_ops / t_fused);
  std::printf("2^3 conv FLOP per iteration          %8.1f GFLOP\n", one.reg2 / 1e9);
  std::printf("fused kernels' throughput            %8.1f GFLOP/s\n", one.reg2 / t_fused / 1e9);
  std::printf("floor (2^3 conv FLOP / conv3d thr.)  %8.3f s   (%.1f GFLOP/s)\n", floor, reg.effectiveGflops(thr));
  std::printf("ratio fused / floor                  %8.2fx\n", t_fused / floor);
  std::printf("peak RSS                             %8.2f GiB  (%.2f GiB after the operator runs)\n",
              peakRssGiB(), rss_ops);
  std::printf("load average at the end: %s\n", loadAverage().c_str());
  return 0;
}

// --- --confidence ----------------------------------------------------------------------------

int confidence(int64_t voxels, int repeats) {
  nn::ModelConfig config = standardConfig();
  config.fusion = nn::SensorFusion::kLearned;
  config.features = nn::FeatureSelection::parse("d,g,n");
  torch::InferenceMode guard;
  torch::manual_seed(0);
  nn::internal::SemanticFusionNet net(config);
  const int64_t side = std::max<int64_t>(8, int64_t(std::lround(std::cbrt(double(voxels)))));
  const int64_t K = config.labels.numLabels();
  nn::internal::SensorTensors sensor;
  sensor.data_term = torch::rand({1, K, side, side, side});
  sensor.features = torch::randn({1, 13, side, side, side});
  sensor.count = (torch::rand({1, 1, side, side, side}) < 0.5).to(torch::kFloat32) * 3;  // half observed
  const int64_t observed = (sensor.count > 0).sum().item<int64_t>();
  std::printf("confidence: %ld^3 voxels, %.2f M observed, %d inputs, %d threads, load %s\n", long(side),
              double(observed) / 1e6, config.features.numInputs(), torch::get_num_threads(), loadAverage().c_str());

  // The floor's throughput: a large matrix product, as the MLP's layers are.
  const torch::Tensor a = torch::randn({1 << 16, 128}), b = torch::randn({128, 128});
  const double mm_gflops = 2.0 * double(1 << 16) * 128 * 128 / medianSeconds(repeats, [&] { torch::mm(a, b); }) / 1e9;
  const std::vector<int64_t> widths = {config.features.numInputs(), 100, 50, 20, 10, 1};
  double flop_per_voxel = 0;
  for (size_t i = 0; i + 1 < widths.size(); ++i) flop_per_voxel += 2.0 * double(widths[i] * widths[i + 1]);

  const double t_all = medianSeconds(repeats, [&] { net->confidence(0, sensor); });
  const torch::Tensor x = torch::randn({observed, int64_t(config.features.numInputs())});
  const double t_mlp = medianSeconds(repeats, [&] { net->confidenceNet(0)->forward(x); });
  const double per_m = 1e6 / double(observed), floor = flop_per_voxel * 1e6 / (mm_gflops * 1e9);
  std::printf("matrix product throughput            %8.1f GFLOP/s ([65536 x 128] x [128 x 128])\n", mm_gflops);
  std::printf("MLP FLOP per observed voxel          %8.0f\n", flop_per_voxel);
  std::printf("MLP forward per M observed voxels    %8.1f ms\n", 1e3 * t_mlp * per_m);
  std::printf("whole confidence() per M observed    %8.1f ms  (gather, standardise, MLP, scatter)\n",
              1e3 * t_all * per_m);
  std::printf("floor (MLP FLOP / mm throughput)     %8.1f ms per M observed voxels\n", 1e3 * floor);
  std::printf("ratio MLP / floor                    %8.2fx\n", t_mlp * per_m / floor);
  std::printf("ratio confidence() / floor           %8.2fx\n", t_all * per_m / floor);
  std::printf("load average at the end: %s\n", loadAverage().c_str());
  return 0;
}

// --- --inference -----------------------------------------------------------------------------

/// Dims near `voxels` with the proportions of 320 × 240 × 196, multiples of 4.
std::array<int, 3> boxDims(double voxels) {
  const double s = std::cbrt(voxels / (320.0 * 240.0 * 196.0));
  auto r = [&](double v) { return std::max(4, int(std::lround(v * s / 4.0)) * 4); };
  return {r(320), r(240), r(196)};
}

int inference(std::array<int, 3> dims, int tile, int margin, double budget_gib, int conv_reps, int iterations) {
  nn::ModelConfig config = standardConfig();
  config.iterations = iterations;
  const int K = config.labels.numLabels();
  core::SceneVolumes scene;
  scene.grid.voxel_size_m = config.voxel_size_m;
  scene.grid.dims = Eigen::Vector3i(dims[0], dims[1], dims[2]);
  scene.labels = config.labels;
  const int64_t V = scene.grid.numVoxels();
  std::printf("inference: %d x %d x %d = %.2f M voxels, K=%d, standard model, %d levels x %d "
              "iterations, %d threads, load %s\n",
              dims[0], dims[1], dims[2], double(V) / 1e6, K, config.levels, config.iterations,
              torch::get_num_threads(), loadAverage().c_str());
  const ConvThroughput thr = measureThroughput(K, conv_reps, 4, 48);

  // ~30 % of the voxels observed once, with a data term uniform in [-1, 1]; 0 elsewhere.
  core::SensorVolumes sensor;
  sensor.name = "kinect";
  sensor.data_term.assign(static_cast<size_t>(V * K), 0.f);
  sensor.count.assign(static_cast<size_t>(V), 0.f);
  uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&] {  // xorshift64*
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return state * 0x2545F4914F6CDD1Dull;
  };
  int64_t observed = 0;
  for (int64_t v = 0; v < V; ++v) {
    if ((next() >> 40) >= uint64_t(0.3 * double(1 << 24))) continue;
    ++observed;
    sensor.count[static_cast<size_t>(v)] = 1.f;
    float* f = sensor.data_term.data() + v * K;
    for (int k = 0; k < K; ++k) f[k] = float(double(next() >> 40) / double(1 << 24)) * 2.f - 1.f;
  }
  scene.sensors.push_back(std::move(sensor));
  std::printf("observed voxels: %.1f %%\n", 100.0 * double(observed) / double(V));

  const nn::ReconstructionModel model = nn::ReconstructionModel::create(config, 0);
  nn::ReconstructOptions ro;
  ro.tile_voxels = tile;
  ro.margin_voxels = margin;
  if (budget_gib > 0) ro.memory_budget_bytes = uint64_t(budget_gib * 1024 * 1024 * 1024);
  size_t last_reported = 0;
  ro.progress = [&](size_t done, size_t total) {
    if (done == total || done - last_reported >= std::max<size_t>(1, total / 10)) {
      std::fprintf(stderr, "  %zu / %zu iterations\n", done, total);
      last_reported = done;
    }
  };
  const double rss_before = peakRssGiB();
  const auto t0 = Clock::now();
  const nn::Reconstruction r = model.reconstruct(scene, ro);
  const double t = seconds(t0, Clock::now());

  const NetFlops run = inferenceFlops(scene.grid, r, config);
  const int64_t m = config.levelMultiple();
  const NetFlops untiled = forwardFlops(1, ceilTo(dims[2], m), ceilTo(dims[1], m),
                                        ceilTo(dims[0], m), K, config.levels, config.iterations);
  const double floor = run.floorSeconds(thr);
  std::printf("tiles                                %8d  (core %d voxels, margin %d; %s)\n", r.tiles,
              r.tile_voxels, r.margin_voxels,
              tile > 0 ? "tile size given" : "chosen from the memory budget");
  std::printf("inference wall time                  %8.1f s\n", t);
  std::printf("conv FLOP of the inference           %8.0f GFLOP  (5^3: %.0f, 2^3: %.0f; untiled "
              "scene %.0f, margins +%.0f %%)\n",
              run.total() / 1e9, run.enc5 / 1e9, run.reg2 / 1e9, untiled.total() / 1e9,
              100.0 * (run.total() / untiled.total() - 1.0));
  std::printf("measured conv3d throughput           %8.1f GFLOP/s (weighted over the inference's convs)\n",
              run.effectiveGflops(thr));
  std::printf("floor (conv FLOP / throughput)       %8.1f s\n", floor);
  std::printf("ratio inference / floor              %8.2fx\n", t / floor);
  std::printf("peak RSS                             %8.2f GiB  (%.2f GiB with the inputs, before "
              "reconstruct)\n",
              peakRssGiB(), rss_before);
  const double per_15m = t * 15e6 / double(V);
  const bool near_goal_size = V > 13.5e6 && V < 16.5e6;
  std::printf("goal: < 120 s for ~15 M voxels on 2 cores: %s (%.1f s%s)\n",
              per_15m < 120 ? "MET" : "NOT MET", near_goal_size ? t : per_15m,
              near_goal_size ? "" : " extrapolated linearly to 15 M voxels");
  std::printf("load average at the end: %s\n", loadAverage().c_str());
  return 0;
}

// --- --margin-curve --------------------------------------------------------------------------

int marginCurve(const std::string& model_path, const std::string& dataset_dir, int tile,
                const std::vector<int>& margins) {
  const nn::ReconstructionModel model = nn::ReconstructionModel::load(model_path);
  const nn::ModelConfig& c = model.config();
  std::string sensor_list;
  for (const auto& s : c.sensors) sensor_list += (sensor_list.empty() ? "" : ",") + s;
  std::printf("margin curve: model %s (%s fusion, sensors %s), dataset %s, %d threads, load %s\n",
              model_path.c_str(), nn::toString(c.fusion).c_str(), sensor_list.c_str(),
              dataset_dir.c_str(), torch::get_num_threads(), loadAverage().c_str());
  const nlohmann::json& rec = model.training();
  if (rec.is_object() && rec.contains("epochs_done")) {
    std::printf("model trained for %d epochs", rec["epochs_done"].get<int>());
    if (rec.contains("log") && !rec["log"].empty() && rec["log"].back().contains("val_sa"))
      std::printf(", last validation SA %.4f", rec["log"].back()["val_sa"].get<double>());
    std::printf("\n");
  }
  const core::Dataset dataset = io::openDataset(dataset_dir);
  pipeline::ModelInputSettings settings;
  settings.voxel_size_m = c.voxel_size_m;
  settings.band_voxels = c.band_voxels;
  settings.features = c.fusion == nn::SensorFusion::kLearned;
  auto t0 = Clock::now();
  const core::SceneVolumes scene = pipeline::fuseModelInput(dataset, c.sensors, settings);
  std::printf("fused in %.1f s: grid %s (%.2f M voxels)\n", seconds(t0, Clock::now()),
              scene.grid.describe().c_str(), double(scene.grid.numVoxels()) / 1e6);
  model.checkCompatible(scene, "dataset '" + dataset_dir + "'");
  const std::vector<uint8_t> observed = scene.observed();

  nn::ReconstructOptions untiled_options;
  untiled_options.tile_voxels = 0;
  untiled_options.memory_budget_bytes = std::numeric_limits<uint64_t>::max() / 2;  // one tile
  t0 = Clock::now();
  const nn::Reconstruction ref = model.reconstruct(scene, untiled_options);
  const double t_ref = seconds(t0, Clock::now());
  if (ref.tiles != 1) throw std::logic_error("the untiled reference ran in tiles");
  const double flops_ref = inferenceFlops(scene.grid, ref, c).total();
  std::printf("untiled: %.2f s, %.0f GFLOP of convolutions (the floor of the times below)\n", t_ref,
              flops_ref / 1e9);
  std::printf("tile %d: %8s %6s %12s %14s %12s %9s %9s %11s\n", tile, "margin", "tiles",
              "labels equal", "equal observed", "max |dp|", "seconds", "x untiled", "conv FLOP x");
  int smallest_ok = -1;
  for (int margin : margins) {
    nn::ReconstructOptions ro;
    ro.tile_voxels = tile;
    ro.margin_voxels = margin;
    t0 = Clock::now();
    const nn::Reconstruction r = model.reconstruct(scene, ro);
    const double t = seconds(t0, Clock::now());
    int64_t equal = 0, equal_obs = 0, n_obs = 0;
    for (size_t v = 0; v < observed.size(); ++v) {
      const bool same = r.labels.labels[v] == ref.labels.labels[v];
      equal += same;
      if (observed[v]) {
        ++n_obs;
        equal_obs += same;
      }
    }
    float max_dp = 0;
    for (size_t i = 0; i < r.probabilities.size(); ++i)
      max_dp = std::max(max_dp, std::abs(r.probabilities[i] - ref.probabilities[i]));
    const double frac = double(equal) / double(observed.size());
    if (smallest_ok < 0 && frac >= 0.999) smallest_ok = r.margin_voxels;
    std::printf("         %8d %6d %11.4f%% %13.4f%% %12.2e %9.2f %8.2fx %10.2fx\n",
                r.margin_voxels, r.tiles, 100.0 * frac,
                100.0 * double(equal_obs) / double(std::max<int64_t>(1, n_obs)), double(max_dp), t,
                t / t_ref, inferenceFlops(scene.grid, r, c).total() / flops_ref);
  }
  if (smallest_ok >= 0)
    std::printf("smallest margin with >= 99.9 %% of the labels equal: %d voxels "
                "(nn::kDefaultTileMargin = %d)\n", smallest_ok, nn::kDefaultTileMargin);
  else
    std::printf("no margin tried reaches 99.9 %% equal labels (nn::kDefaultTileMargin = %d)\n",
                nn::kDefaultTileMargin);
  return 0;
}

void usage() {
  std::fprintf(stderr,
               "usage: bench_nn --train-step [--repeats N]\n"
               "       bench_nn --inference [--voxels N | --dims X,Y,Z] [--iterations N] [--tile T] [--margin M] "
               "[--budget-gib G]\n"
               "       bench_nn --margin-curve MODEL DATASET_DIR [--tile T] [--margins 0,4,...]\n"
               "       bench_nn --iteration [--voxels N | --dims X,Y,Z] [--repeats N]\n"
               "       bench_nn --confidence [--voxels N]\n"
               "       bench_nn --conv [--conv-dim D]   (the floor's conv3d throughput only)\n"
               "common: [--threads N (2)] [--conv-reps N (3)]\n");
}

}  // namespace

int main(int argc, char** argv) {
  core::applyStartupEnvironment(argv, false);  // as the semfuse CLI does for the networks
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // long runs: show each line as it is printed
  core::keepFreedMemory();
  std::string mode, model_path, dataset_dir;
  int repeats = 3, iterations = 50, threads = 2, conv_reps = 3, conv_dim = 48, tile = -1, margin = nn::kDefaultTileMargin;
  double voxels = 0, budget_gib = 0;
  std::array<int, 3> dims{320, 240, 196};
  std::vector<int> margins = {0, 4, 8, 12, 16, 24, 32};
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--train-step" || a == "--inference" || a == "--iteration" || a == "--confidence" ||
          a == "--conv") {
        mode = a;
      } else if (a == "--margin-curve") {
        mode = a;
        model_path = value();
        dataset_dir = value();
      } else if (a == "--iterations") {
        iterations = std::max(0, std::stoi(value()));
      } else if (a == "--repeats") {
        repeats = std::max(1, std::stoi(value()));
      } else if (a == "--threads") {
        threads = std::stoi(value());
      } else if (a == "--conv-reps") {
        conv_reps = std::max(1, std::stoi(value()));
      } else if (a == "--conv-dim") {
        conv_dim = std::max(8, std::stoi(value()));
      } else if (a == "--voxels") {
        voxels = std::stod(value());
      } else if (a == "--dims") {
        const std::vector<int> d = parseInts(value());
        if (d.size() != 3) throw std::invalid_argument("--dims needs X,Y,Z");
        dims = {d[0], d[1], d[2]};
      } else if (a == "--tile") {
        tile = std::stoi(value());
      } else if (a == "--margin") {
        margin = std::stoi(value());
      } else if (a == "--margins") {
        margins = parseInts(value());
      } else if (a == "--budget-gib") {
        budget_gib = std::stod(value());
      } else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        throw std::invalid_argument("unknown argument '" + a + "'");
      }
    }
    if (mode.empty()) {
      usage();
      return 2;
    }
    nn::setComputeThreads(threads);
    if (mode == "--conv") {
      measureThroughput(12, conv_reps, 4, conv_dim);
      return 0;
    }
    if (mode == "--train-step") return trainStep(repeats, conv_reps);
    if (mode == "--confidence") return confidence(voxels > 0 ? int64_t(voxels) : int64_t(4e6), repeats);
    if (mode == "--iteration") {
      if (voxels > 0) dims = boxDims(voxels);
      return iteration(dims, repeats, conv_reps);
    }
    if (mode == "--inference") {
      if (voxels > 0) dims = boxDims(voxels);
      return inference(dims, std::max(0, tile), margin, budget_gib, conv_reps, iterations);
    }
    return marginCurve(model_path, dataset_dir, tile > 0 ? tile : 32, margins);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_nn: error: %s\n", e.what());
    return 1;
  }
}
