// Tests of the unrolled multi-level primal-dual network (docs/method.md §5).
#include "nn/internal/primal_dual_net.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::nn::internal {
namespace {

using torch::Tensor;

PrimalDualNet makeNet(int64_t K, int64_t levels, int64_t iterations, bool exact = false) {
  return PrimalDualNet(
      PrimalDualNetOptions(K).levels(levels).iterations(iterations).exact_adjoint(exact));
}

/// Replaces every parameter by N(0, std²) values so that no operator is near-trivial (the real
/// initialisation makes W ≈ 0 and R ≈ 0, which would hide most of the Jacobian).
void randomiseParameters(torch::nn::Module& net, double std) {
  torch::NoGradGuard no_grad;
  for (auto& p : net.parameters()) p.normal_(0.0, std);
}

/// Mean cross-entropy of probabilities p [N, K, ...] against labels [N, ...].
Tensor crossEntropy(const Tensor& p, const Tensor& target) {
  return -torch::log(p + 1e-12).gather(1, target.unsqueeze(1)).mean();
}

double innerProduct(const Tensor& a, const Tensor& b) { return (a * b).sum().item<double>(); }

// --- (a) gradient check ------------------------------------------------------------------------

/// Compares autograd with central differences on a sample of entries of `leaves`. `loss` must
/// recompute the scalar from the current leaf values. Returns the number of sampled entries with
/// a non-zero gradient (so callers can make sure the check is not vacuous).
int checkGradients(const std::function<Tensor()>& loss, const std::vector<Tensor>& leaves,
                   const std::vector<std::string>& names, int samples_per_leaf) {
  const Tensor value = loss();
  const std::vector<Tensor> grads =
      torch::autograd::grad({value}, leaves, /*grad_outputs=*/{}, /*retain_graph=*/false,
                            /*create_graph=*/false, /*allow_unused=*/true);
  const double h = 1e-5;  // central differences: O(h²) truncation, ~1e-9 round-off here
  int nonzero = 0;
  for (size_t i = 0; i < leaves.size(); ++i) {
    Tensor flat = leaves[i].view({-1});
    const Tensor g = grads[i].defined() ? grads[i].reshape({-1}) : torch::zeros_like(flat);
    for (int s = 0; s < samples_per_leaf; ++s) {
      const int64_t j = torch::randint(flat.numel(), {1}).item<int64_t>();
      double plus = 0, minus = 0;
      {
        torch::NoGradGuard no_grad;
        const double v = flat[j].item<double>();
        flat[j].fill_(v + h);
        plus = loss().item<double>();
        flat[j].fill_(v - h);
        minus = loss().item<double>();
        flat[j].fill_(v);
      }
      const double numeric = (plus - minus) / (2 * h);
      const double analytic = g[j].item<double>();
      const double scale = std::max(std::abs(numeric), std::abs(analytic));
      EXPECT_LE(std::abs(numeric - analytic), 1e-5 * scale + 1e-9)
          << names[i] << "[" << j << "]: autograd " << analytic << " vs finite differences "
          << numeric;
      if (analytic != 0.0) ++nonzero;
    }
  }
  return nonzero;
}

class PrimalDualGradCheck : public ::testing::TestWithParam<bool> {};

TEST_P(PrimalDualGradCheck, OneMultiLevelIterationMatchesFiniteDifferences) {
  torch::manual_seed(7);
  const int64_t K = 3, L = 3, n = 8;  // levels 8³, 4³, 2³
  PrimalDualNet net = makeNet(K, L, 1, /*exact=*/GetParam());
  net->to(torch::kFloat64);
  randomiseParameters(*net, 0.3);
  const auto dopt = torch::TensorOptions().dtype(torch::kFloat64);
  const Tensor f = torch::randn({1, K, n, n, n}, dopt).requires_grad_(true);

  // A random state on every level (the 1/K, 0 initialisation would leave many terms inert).
  PrimalDualState start;
  for (int64_t l = 0; l < L; ++l) {
    const int64_t s = n >> l;
    start.u.push_back(torch::rand({1, K, s, s, s}, dopt).requires_grad_(true));
    start.u_bar.push_back((1.4 * torch::rand({1, K, s, s, s}, dopt) - 0.2).requires_grad_(true));
    start.m.push_back((0.5 * torch::randn({1, 3 * K, s, s, s}, dopt)).requires_grad_(true));
    start.lambda.push_back((0.3 * torch::randn({1, 1, s, s, s}, dopt)).requires_grad_(true));
  }
  // Random fixed weights of every output so that the loss depends on the whole new state.
  std::vector<Tensor> coef;
  auto all = [&](const PrimalDualState& s) {
    std::vector<Tensor> v;
    for (int64_t l = 0; l < L; ++l) {
      v.insert(v.end(), {s.u[l], s.u_bar[l], s.m[l], s.lambda[l]});
    }
    return v;
  };
  for (const auto& t : all(start)) coef.push_back(torch::randn_like(t));

  auto loss = [&]() {
    PrimalDualState s = start;
    const std::vector<Tensor> f_tilde = net->encode(f);
    net->iterate(s, f_tilde);
    Tensor total = torch::zeros({}, dopt);
    const auto outs = all(s);
    for (size_t i = 0; i < outs.size(); ++i) total = total + (coef[i] * outs[i]).sum();
    return total;
  };

  std::vector<Tensor> leaves{f};
  std::vector<std::string> names{"f"};
  for (const auto& np : net->named_parameters()) {
    leaves.push_back(np.value());
    names.push_back(np.key());
  }
  const std::vector<std::string> state_names{"u", "u_bar", "m", "lambda"};
  const auto state = all(start);
  for (size_t i = 0; i < state.size(); ++i) {
    leaves.push_back(state[i]);
    names.push_back(state_names[i % 4] + std::to_string(i / 4));
  }
  const int nonzero = checkGradients(loss, leaves, names, /*samples_per_leaf=*/4);
  // Clipping zeroes some entries' gradients; most sampled entries must still be exercised.
  EXPECT_GT(nonzero, static_cast<int>(leaves.size()) * 2);
}

INSTANTIATE_TEST_SUITE_P(ReferenceAndExactAdjoint, PrimalDualGradCheck, ::testing::Bool());

TEST(PrimalDualNet, WholeForwardGradientMatchesFiniteDifferences) {
  // The full network (encoding, 3 iterations, decoding) on a 4³ volume with 2 levels.
  torch::manual_seed(11);
  const int64_t K = 3;
  PrimalDualNet net = makeNet(K, 2, 3);
  net->to(torch::kFloat64);
  randomiseParameters(*net, 0.2);
  const Tensor f = torch::randn({1, K, 4, 4, 4}, torch::kFloat64).requires_grad_(true);
  const Tensor coef = torch::randn({1, K, 4, 4, 4}, torch::kFloat64);
  auto loss = [&]() { return (coef * net->forward(f)).sum(); };
  std::vector<Tensor> leaves{f};
  std::vector<std::string> names{"f"};
  for (const auto& np : net->named_parameters()) {
    leaves.push_back(np.value());
    names.push_back(np.key());
  }
  EXPECT_GT(checkGradients(loss, leaves, names, 3), static_cast<int>(leaves.size()));
}

// --- (b) adjoints -------------------------------------------------------------------------------

TEST(PrimalDualNet, TransposedOperatorsAreExactAdjoints) {
  torch::manual_seed(3);
  const int64_t K = 4;
  PrimalDualNet net = makeNet(K, 3, 1, /*exact=*/true);
  net->to(torch::kFloat64);
  randomiseParameters(*net, 1.0);
  const auto dopt = torch::TensorOptions().dtype(torch::kFloat64);
  // Non-cubic dims so that a swapped axis would show: level 0 is 8×12×16 (D×H×W).
  const std::vector<int64_t> dims{8, 12, 16};
  auto level_shape = [&](int64_t c, int64_t l) {
    return std::vector<int64_t>{2, c, dims[0] >> l, dims[1] >> l, dims[2] >> l};
  };
  torch::NoGradGuard no_grad;
  for (int64_t l = 0; l < 3; ++l) {
    const Tensor u = torch::randn(level_shape(K, l), dopt);
    const Tensor m = torch::randn(level_shape(3 * K, l), dopt);
    const double lhs = innerProduct(net->applyW1(l, u), m),
                 rhs = innerProduct(u, net->applyW1T(l, m));
    EXPECT_NEAR(lhs, rhs, 1e-6 * std::max(1.0, std::abs(lhs))) << "W1 level " << l;
    EXPECT_GT(std::abs(lhs), 1.0);
  }
  for (int64_t l = 0; l + 1 < 3; ++l) {
    const Tensor u_coarse = torch::randn(level_shape(K, l + 1), dopt);
    const Tensor m_fine = torch::randn(level_shape(3 * K, l), dopt);
    const double lhs = innerProduct(net->applyCross(l, u_coarse), m_fine);
    const double rhs = innerProduct(u_coarse, net->applyCrossT(l, m_fine));
    EXPECT_NEAR(lhs, rhs, 1e-6 * std::max(1.0, std::abs(lhs))) << "Up∘W2 level " << l;
    EXPECT_GT(std::abs(lhs), 1.0);
    const Tensor m_coarse = torch::randn(level_shape(3 * K, l + 1), dopt);
    EXPECT_NEAR(innerProduct(net->applyW2(l, u_coarse), m_coarse),
                innerProduct(u_coarse, net->applyW2T(l, m_coarse)),
                1e-6 * std::max(1.0, std::abs(lhs)))
        << "W2 level " << l;
  }
  // Wᵀ is the reference's conv3d_transpose with the same weights, cropped to the input size.
  for (int64_t l = 0; l < 3; ++l) {
    const Tensor m = torch::randn(level_shape(3 * K, l), dopt);
    const Tensor t = torch::nn::functional::conv_transpose3d(m, net->level(l)->w1);
    const Tensor cropped = t.slice(2, 0, m.size(2)).slice(3, 0, m.size(3)).slice(4, 0, m.size(4));
    EXPECT_TRUE(torch::allclose(net->applyW1T(l, m), cropped, 1e-12, 1e-12)) << "level " << l;
  }
  // Up and Upᵀ on their own.
  const Tensor x = torch::randn({1, 2, 3, 4, 5}, dopt), y = torch::randn({1, 2, 6, 8, 10}, dopt);
  EXPECT_NEAR(innerProduct(upsample2(x), y), innerProduct(x, upsample2Adjoint(y)), 1e-9);
}

TEST(PrimalDualNet, ReferenceCrossTermIsNotTheAdjoint) {
  // Documents the default: Up(W2_ℓᵀ m_{ℓ+1}) (reference) differs from the exact
  // W2_{ℓ−1}ᵀ Upᵀ m_{ℓ−1}, so the two modes give different iterates for L > 1, and the same for
  // L = 1.
  torch::manual_seed(5);
  const Tensor f = torch::randn({1, 3, 8, 8, 8});
  for (int64_t L : {1, 2}) {
    torch::manual_seed(9);
    PrimalDualNet ref = makeNet(3, L, 5, false);
    torch::manual_seed(9);
    PrimalDualNet exact = makeNet(3, L, 5, true);
    {
      torch::NoGradGuard no_grad;
      for (auto* n : {&ref, &exact}) {
        torch::manual_seed(2);
        randomiseParameters(**n, 0.2);
      }
    }
    torch::NoGradGuard no_grad;
    const Tensor a = ref->forward(f), b = exact->forward(f);
    if (L == 1) {
      EXPECT_TRUE(torch::allclose(a, b, 0, 0));
    } else {
      EXPECT_GT((a - b).abs().max().item<double>(), 1e-4);
    }
  }
}

// --- (c) TV segmentation -----------------------------------------------------------------------

/// Euclidean projection of every voxel's K-vector onto the probability simplex (sort-based).
Tensor projectSimplex(const Tensor& u) {
  const int64_t K = u.size(1);
  const Tensor sorted = std::get<0>(u.sort(1, /*descending=*/true));
  const Tensor css = sorted.cumsum(1) - 1.0;
  const Tensor ks = torch::arange(1, K + 1, u.options()).view({1, K, 1, 1, 1});
  const Tensor rho = (sorted - css / ks > 0).sum(1, /*keepdim=*/true);  // ≥ 1 always
  const Tensor theta = css.gather(1, rho - 1) / rho.to(u.scalar_type());
  return (u - theta).clamp_min(0.0);
}

TEST(PrimalDualNet, ForwardDifferenceSolverMinimisesTvSegmentationEnergy) {
  torch::manual_seed(21);
  const int64_t K = 2, D = 8, H = 8, W = 16;
  const int64_t iterations = 400;
  PrimalDualNet net = makeNet(K, /*levels=*/1, iterations);
  net->to(torch::kFloat64);
  {
    // No learned layers: R₀ = 0 (so f̃ = f), W2 does not exist at L = 1, and W1 is the
    // forward-difference stencil per label: channel 3k + c holds ∂_c u_k, c = x, y, z.
    torch::NoGradGuard no_grad;
    for (auto& p : net->parameters()) p.zero_();
    Tensor w1 = net->level(0)->w1;
    for (int64_t k = 0; k < K; ++k) {
      for (int64_t c = 0; c < 3; ++c) {
        w1[3 * k + c][k][0][0][0] = -1.0;
        const int64_t dz = c == 2, dy = c == 1, dx = c == 0;
        w1[3 * k + c][k][dz][dy][dx] = 1.0;
      }
    }
  }
  // Toy: label 0 for x < 8, label 1 for x ≥ 8; data term −1 for the true label plus N(0, 0.6²)
  // noise (the per-voxel argmax of −f is wrong on ~10 % of the voxels).
  const auto dopt = torch::TensorOptions().dtype(torch::kFloat64);
  const Tensor truth = (torch::arange(W, torch::kLong) >= W / 2)
                           .to(torch::kLong)
                           .view({1, 1, 1, W})
                           .expand({1, D, H, W});
  const Tensor onehot = torch::one_hot(truth, K).permute({0, 4, 1, 2, 3}).to(torch::kFloat64);
  const Tensor f = -onehot + 0.6 * torch::randn({1, K, D, H, W}, dopt);
  ASSERT_GT((std::get<1>((-f).max(1)) != truth).sum().item<int64_t>(), 50);

  auto energy = [&](const Tensor& u) {
    const Tensor g = net->applyW1(0, u).view({1, K, 3, D, H, W});
    return ((g * g).sum(2).sqrt().sum() + (f * u).sum()).item<double>();
  };

  torch::NoGradGuard no_grad;
  const std::vector<Tensor> f_tilde = net->encode(f);
  ASSERT_TRUE(torch::allclose(f_tilde[0], f, 0, 0));  // R₀ = 0
  PrimalDualState s = net->initialState(f_tilde);
  std::vector<double> e_raw, e_ergodic;
  Tensor u_sum = torch::zeros_like(s.u[0]);
  for (int64_t i = 0; i < iterations; ++i) {
    net->iterate(s, f_tilde);
    u_sum += s.u[0];
    e_raw.push_back(energy(projectSimplex(s.u[0])));
    e_ergodic.push_back(energy(projectSimplex(u_sum / double(i + 1))));
  }
  // What Chambolle–Pock (2011, Thm. 1) guarantees for στ‖K‖² < 1 (here ‖K‖² ≤ 12 + K, στ = 0.04)
  // is convergence of the iterates and an O(1/N) primal-dual gap for the ergodic average, not a
  // monotone primal energy, and indeed the raw (simplex-projected) iterates overshoot during the
  // first ~20 iterations (this toy: 4 rises, the largest +25 %, the last at iteration 21). We
  // therefore test, after a burn-in of 30 iterations, that the energy of the projected raw
  // iterate and of the projected ergodic average never rise by more than a relative 1e-6 (an
  // observed property of this toy that holds with a margin, not a theorem), that the raw energy
  // ends well below its start, and the segmentation.
  const int64_t burn_in = 30;
  for (int64_t i = burn_in + 1; i < iterations; ++i) {
    EXPECT_LE(e_raw[i], e_raw[i - 1] + 1e-6 * std::abs(e_raw[i - 1]))
        << "energy rose at iteration " << i;
    EXPECT_LE(e_ergodic[i], e_ergodic[i - 1] + 1e-6 * std::abs(e_ergodic[i - 1]))
        << "ergodic energy rose at iteration " << i;
  }
  EXPECT_LT(e_raw.back(), e_raw[burn_in]);
  EXPECT_LT(e_raw.back(), e_raw[0]);
  EXPECT_LE(e_raw.back(), e_ergodic.back() * (1 - 1e-9) + 1e-6 * std::abs(e_ergodic.back()));
  // The last quarter of the raw energies is flat: converged.
  for (int64_t i = 3 * iterations / 4; i < iterations; ++i) {
    EXPECT_NEAR(e_raw[i], e_raw.back(), 1e-3 * std::abs(e_raw.back())) << "iteration " << i;
  }
  const Tensor labels = std::get<1>(s.u[0].max(1));
  EXPECT_EQ((labels != truth).sum().item<int64_t>(), 0);
  const double sum_err = (s.u[0].sum(1) - 1.0).abs().max().item<double>();
  EXPECT_LT(sum_err, 5e-3);  // λ enforces Σ_k u_k = 1 only in the limit
  std::printf("TV toy: energy %.4f (first %.4f, ergodic %.4f), simplex violation %.2e\n",
              e_raw.back(), e_raw[0], e_ergodic.back(), sum_err);
}

// --- (d) shapes, probabilities, gradients, serialisation, input checks ---------------------------

TEST(PrimalDualNet, ParameterCountMatchesFormula) {
  for (int64_t K : {2, 12}) {
    for (int64_t L : {1, 3}) {
      PrimalDualNet net = makeNet(K, L, 1);
      const int64_t residual = 3 * (125 * K * K + K);  // three conv5³ K→K with biases
      const int64_t kernel = 8 * K * 3 * K;            // a 2×2×2 K→3K kernel, no bias
      // R_ℓ and W1_ℓ on every level, W2_ℓ on all but the coarsest, and R′.
      const int64_t expected = L * residual + (2 * L - 1) * kernel + residual;
      EXPECT_EQ(countParameters(*net), expected) << "K=" << K << " L=" << L;
    }
  }
  EXPECT_EQ(countParameters(*makeNet(12, 3, 50)), 233424);
}

TEST(PrimalDualNet, OutputShapesAndProbabilities) {
  torch::manual_seed(1);
  PrimalDualNet net = makeNet(5, 3, 4);
  const Tensor f = torch::randn({2, 5, 8, 12, 4});
  torch::NoGradGuard no_grad;
  const Tensor p = net->forward(f);
  EXPECT_EQ(p.sizes(), f.sizes());
  EXPECT_TRUE(torch::allclose(p.sum(1), torch::ones({2, 8, 12, 4}), 1e-5, 1e-5));
  EXPECT_GE(p.min().item<float>(), 0.f);
  const PrimalDualState s = net->solve(f);
  ASSERT_EQ(s.u.size(), 3u);
  for (int64_t l = 0; l < 3; ++l) {
    const std::vector<int64_t> want{2, 5, 8 >> l, 12 >> l, 4 >> l};
    EXPECT_EQ(s.u[l].sizes(), torch::IntArrayRef(want));
    EXPECT_EQ(s.m[l].size(1), 15);
    EXPECT_EQ(s.lambda[l].size(1), 1);
    EXPECT_LE(s.u[l].max().item<float>(), 1.f);
    EXPECT_GE(s.u[l].min().item<float>(), 0.f);
    // Π keeps every label's 3-vector in the unit ball.
    const Tensor m = s.m[l].view({2, 5, 3, 8 >> l, 12 >> l, 4 >> l});
    EXPECT_LE((m * m).sum(2).max().item<float>(), 1.f + 1e-5f);
  }
}

TEST(PrimalDualNet, GradientsReachEveryParameter) {
  torch::manual_seed(2);
  for (bool exact : {false, true}) {
    PrimalDualNet net = makeNet(4, 3, 3, exact);
    const Tensor f = torch::randn({1, 4, 8, 8, 8});
    const Tensor target = torch::randint(4, {1, 8, 8, 8}, torch::kLong);
    net->zero_grad();
    const Tensor p = net->forward(f);
    crossEntropy(p, target).backward();
    for (const auto& np : net->named_parameters()) {
      const Tensor& g = np.value().grad();
      ASSERT_TRUE(g.defined()) << np.key();
      EXPECT_GT(g.abs().max().item<float>(), 0.f) << np.key() << " exact=" << exact;
      EXPECT_TRUE(torch::isfinite(g).all().item<bool>()) << np.key();
    }
  }
}

TEST(PrimalDualNet, CheckpointedSegmentsGiveTheSameGradients) {
  // 7 iterations in segments of 3 (3 + 3 + 1) against the full graph, both modes, double.
  for (bool exact : {false, true}) {
    torch::manual_seed(8);
    const Tensor f = torch::randn({1, 3, 8, 8, 8}, torch::kFloat64);
    const Tensor target = torch::randint(3, {1, 8, 8, 8}, torch::kLong);
    std::vector<std::vector<Tensor>> grads;
    std::vector<Tensor> outputs;
    for (int64_t seg : {0, 3}) {
      torch::manual_seed(9);
      PrimalDualNet net(
          PrimalDualNetOptions(3).levels(3).iterations(7).exact_adjoint(exact).checkpoint_segment(
              seg));
      net->to(torch::kFloat64);
      randomiseParameters(*net, 0.1);
      const Tensor fi = f.clone().requires_grad_(true);
      const Tensor p = net->forward(fi);
      crossEntropy(p, target).backward();
      outputs.push_back(p.detach());
      std::vector<Tensor> g{fi.grad()};
      for (const auto& q : net->parameters()) g.push_back(q.grad());
      grads.push_back(g);
    }
    EXPECT_TRUE(torch::allclose(outputs[0], outputs[1], 0, 0));
    ASSERT_EQ(grads[0].size(), grads[1].size());
    for (size_t i = 0; i < grads[0].size(); ++i) {
      ASSERT_TRUE(grads[1][i].defined()) << i;
      EXPECT_TRUE(torch::allclose(grads[0][i], grads[1][i], 1e-10, 1e-14))
          << "gradient " << i << " exact=" << exact << ": max diff "
          << (grads[0][i] - grads[1][i]).abs().max().item<double>();
      EXPECT_GT(grads[1][i].abs().max().item<double>(), 0.0) << i;
    }
  }
}

TEST(PrimalDualNet, SaveLoadRoundTripGivesIdenticalOutputs) {
  torch::manual_seed(4);
  PrimalDualNet a = makeNet(3, 2, 5);
  torch::manual_seed(5);
  PrimalDualNet b = makeNet(3, 2, 5);
  const Tensor f = torch::randn({1, 3, 4, 8, 8});
  torch::NoGradGuard no_grad;
  ASSERT_FALSE(torch::equal(a->forward(f), b->forward(f)));
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("semfuse_pdnet_" + std::to_string(::getpid()) + ".pt"))
                               .string();
  torch::save(a, path);
  torch::load(b, path);
  std::filesystem::remove(path);
  EXPECT_TRUE(torch::equal(a->forward(f), b->forward(f)));
}

TEST(PrimalDualNet, RejectsBadInputsAndPadsToTheLevelMultiple) {
  PrimalDualNet net = makeNet(3, 3, 1);
  EXPECT_EQ(net->levelMultiple(), 4);
  torch::NoGradGuard no_grad;
  EXPECT_THROW(net->forward(torch::zeros({1, 3, 8, 6, 8})), std::invalid_argument);
  EXPECT_THROW(net->forward(torch::zeros({1, 3, 2, 4, 4})), std::invalid_argument);
  EXPECT_THROW(net->forward(torch::zeros({1, 2, 8, 8, 8})), std::invalid_argument);
  EXPECT_THROW(net->forward(torch::zeros({3, 8, 8, 8})), std::invalid_argument);
  EXPECT_THROW(PrimalDualNet(PrimalDualNetOptions(1)), std::invalid_argument);
  EXPECT_THROW(PrimalDualNet(PrimalDualNetOptions(3).levels(0)), std::invalid_argument);
  try {
    net->forward(torch::zeros({1, 3, 8, 6, 8}));
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("multiples of 4"), std::string::npos) << e.what();
  }
  const Tensor x = torch::randn({1, 3, 5, 6, 9});
  const Tensor padded = padToMultiple(x, net->levelMultiple());
  EXPECT_EQ(padded.sizes(), torch::IntArrayRef({1, 3, 8, 8, 12}));
  EXPECT_TRUE(torch::equal(padded.slice(2, 0, 5).slice(3, 0, 6).slice(4, 0, 9), x));
  EXPECT_NEAR(padded.abs().sum().item<float>(), x.abs().sum().item<float>(), 1e-3);
  EXPECT_NO_THROW(net->forward(padded));
}

TEST(PrimalDualNet, VolumeTensorConversionFollowsTheGridLayout) {
  const int64_t nx = 3, ny = 2, nz = 4, K = 2;
  std::vector<float> v(nx * ny * nz * K);
  for (size_t i = 0; i < v.size(); ++i) v[i] = float(i);
  const Tensor t = volumeToTensor(v, nx, ny, nz, K);
  EXPECT_EQ(t.sizes(), torch::IntArrayRef({1, K, nz, ny, nx}));
  // Voxel (i, j, k) label l lives at ((i + nx·(j + ny·k))·K + l) in the core layout.
  EXPECT_EQ(t[0][1][3][1][2].item<float>(), float(((2 + nx * (1 + ny * 3)) * K) + 1));
  EXPECT_EQ(tensorToVolume(t), v);
  EXPECT_THROW(volumeToTensor(v, nx, ny, nz, 3), std::invalid_argument);
  // The tensor owns its values, also for one channel (where the permute is a no-op view).
  std::vector<float> one(nx * ny * nz, 2.f);
  const Tensor c = volumeToTensor(one, nx, ny, nz, 1);
  std::fill(one.begin(), one.end(), -1.f);
  EXPECT_EQ(c.min().item<float>(), 2.f);
}

}  // namespace
}  // namespace semfuse::nn::internal
