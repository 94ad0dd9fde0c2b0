// The fused kernels against the operator-by-operator iteration: the forward iteration (what
// reconstruct runs) and the hand-written reverse pass (what training runs).
#include "nn/internal/fused_primal_dual.h"
#include "nn/internal/fused_solve.h"
#include "nn/internal/primal_dual_net.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdio>
#include <ostream>
#include <stdexcept>
#include <string>
#include <tuple>

namespace semfuse::nn::internal {
namespace {

struct Case {
  int64_t K, levels, d, h, w;
  bool exact;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << "K=" << c.K << " levels=" << c.levels << " " << c.d << "x" << c.h << "x" << c.w
      << (c.exact ? " exact adjoint" : " reference");
}

/// "K12_L3_8x12x20_reference": readable ctest names (the default prints the struct's bytes,
/// padding included, which changes from build to build).
std::string caseName(const ::testing::TestParamInfo<Case>& info) {
  const Case& c = info.param;
  return "K" + std::to_string(c.K) + "_L" + std::to_string(c.levels) + "_" + std::to_string(c.d) + "x" +
         std::to_string(c.h) + "x" + std::to_string(c.w) + (c.exact ? "_exact" : "_reference");
}

class FusedPrimalDualTest : public ::testing::TestWithParam<Case> {};

// The fused solver runs the same iteration: every level's u, m and λ agree with
// PrimalDualNetImpl::iterate after several iterations, with weights large enough that the
// convolutions, the unit-ball projection (‖·‖ > 1 in many voxels), the clip and both cross-level
// terms all act.
TEST_P(FusedPrimalDualTest, MatchesTheOperatorIteration) {
  const Case c = GetParam();
  torch::manual_seed(3);
  PrimalDualNet net(PrimalDualNetOptions(c.K).levels(c.levels).iterations(6).exact_adjoint(c.exact));
  {
    torch::NoGradGuard no_grad;
    for (int64_t l = 0; l < c.levels; ++l) {
      net->level(l)->w1.normal_(0.0, 0.4);
      if (net->level(l)->w2.defined()) net->level(l)->w2.normal_(0.0, 0.4);
    }
  }
  torch::InferenceMode inference;
  const torch::Tensor f = torch::randn({1, c.K, c.d, c.h, c.w}) * 2.0;
  // The float iteration's own rounding error, measured against the same iteration in double,
  // is the tolerance: the fused kernels sum in another order, and with these large weights
  // (στ‖K‖² > 1) rounding differences grow over the iterations.
  PrimalDualNet exact(PrimalDualNetOptions(c.K).levels(c.levels).iterations(6).exact_adjoint(c.exact));
  {
    torch::NoGradGuard no_grad;
    const auto src = net->parameters(), dst = exact->parameters();
    for (size_t i = 0; i < src.size(); ++i) dst[i].set_data(src[i].to(torch::kFloat64));
  }
  const std::vector<torch::Tensor> f_tilde = net->encode(f);
  std::vector<torch::Tensor> f_tilde64;
  for (const auto& t : f_tilde) f_tilde64.push_back(t.to(torch::kFloat64));
  PrimalDualState reference = net->initialState(f_tilde), reference64 = exact->initialState(f_tilde64);
  FusedPrimalDual fused(*net, f_tilde);
  for (int i = 0; i < 6; ++i) {
    net->iterate(reference, f_tilde);
    exact->iterate(reference64, f_tilde64);
    fused.iterate();
  }
  int64_t projected = 0;
  for (int64_t l = 0; l < c.levels; ++l) {
    // Mean and max of |error| against double: the mean is the stable statistic; the max (one
    // voxel near a clip or projection boundary) gets a wider factor.
    auto errors = [](const torch::Tensor& a, const torch::Tensor& b) {
      const torch::Tensor e = (a.to(torch::kFloat64) - b).abs();
      return std::pair<double, double>{e.mean().item<double>(), e.max().item<double>()};
    };
    auto check = [&](const char* what, const torch::Tensor& fused_value, const torch::Tensor& float_value,
                     const torch::Tensor& double_value) {
      const auto [mean, max] = errors(fused_value, double_value);
      const auto [floor_mean, floor_max] = errors(float_value, double_value);
      std::printf("level %lld %-6s error vs double, fused / operators: mean %.2e / %.2e, max %.2e / %.2e\n",
                  static_cast<long long>(l), what, mean, floor_mean, max, floor_max);
      EXPECT_LE(mean, 3 * floor_mean + 1e-8) << what << " level " << l;
      EXPECT_LE(max, 10 * floor_max + 1e-7) << what << " level " << l;
    };
    check("u", fused.primal(l), reference.u[l], reference64.u[l]);
    check("m", fused.dual(l), reference.m[l], reference64.m[l]);
    check("lambda", fused.multiplier(l), reference.lambda[l], reference64.lambda[l]);
    const torch::Tensor m = reference.m[l].reshape({c.K, 3, -1});
    projected += ((m * m).sum(1) > 0.999).sum().item<int64_t>();
  }
  // Not vacuous: the primal moved far from 1/K and the projection was active.
  EXPECT_GT((reference.u[0] - 1.0 / double(c.K)).abs().max().item<double>(), 0.5);
  EXPECT_GT(projected, 100);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, FusedPrimalDualTest,
    ::testing::Values(Case{12, 3, 8, 12, 20, false},  // the real K; rows of 20/10/5 voxels: tails
                      Case{12, 3, 8, 12, 20, true},   // exact adjoint
                      Case{5, 2, 6, 4, 14, false},    // other widths (3K = 15 → 16, K = 5 → 8)
                      Case{3, 1, 5, 7, 9, false}),    // one level, odd sizes
    caseName);

/// Weights large enough that the projection and the clip act in many voxels (in trained models
/// they do; at the initial N(0, 0.001²) neither would).
void largeWeights(PrimalDualNet& net, int64_t levels) {
  torch::NoGradGuard no_grad;
  for (int64_t l = 0; l < levels; ++l) {
    net->level(l)->w1.normal_(0.0, 0.4);
    if (net->level(l)->w2.defined()) net->level(l)->w2.normal_(0.0, 0.4);
  }
}

class FusedSolveGradientTest : public ::testing::TestWithParam<Case> {};

// In double precision, the gradients of a loss of u₀ with respect to every encoded data term and
// every W1/W2 agree between the hand-written reverse pass and autograd through the operator
// iteration, for a batch of two different volumes and 7 iterations in checkpointed segments of
// 3 (3 + 3 + 1: a partial last segment).
TEST_P(FusedSolveGradientTest, MatchesAutogradThroughTheOperators) {
  const Case c = GetParam();
  torch::manual_seed(5);
  PrimalDualNet net(PrimalDualNetOptions(c.K).levels(c.levels).iterations(7).exact_adjoint(c.exact).checkpoint_segment(3));
  largeWeights(net, c.levels);
  net->to(torch::kFloat64);
  const torch::Tensor f = torch::randn({2, c.K, c.d, c.h, c.w}, torch::kFloat64) * 2.0;
  std::vector<torch::Tensor> f_tilde;
  {
    torch::NoGradGuard no_grad;
    for (const auto& t : net->encode(f)) f_tilde.push_back(t.detach().requires_grad_(true));
  }
  const torch::Tensor weights = torch::randn({2, c.K, c.d, c.h, c.w}, torch::kFloat64);
  std::vector<torch::Tensor> params;
  for (int64_t l = 0; l < c.levels; ++l) {
    params.push_back(net->level(l)->w1);
    if (net->level(l)->w2.defined()) params.push_back(net->level(l)->w2);
  }
  std::vector<torch::Tensor> targets(f_tilde);
  targets.insert(targets.end(), params.begin(), params.end());

  PrimalDualState state = net->initialState(f_tilde);
  for (int i = 0; i < 7; ++i) net->iterate(state, f_tilde);
  const torch::Tensor u_operators = state.u[0];
  const auto g_operators = torch::autograd::grad({(u_operators * weights).sum()}, targets);
  const torch::Tensor u_fused = fusedSolve(*net, f_tilde);
  const auto g_fused = torch::autograd::grad({(u_fused * weights).sum()}, targets);

  EXPECT_LT((u_fused - u_operators).abs().max().item<double>(), 1e-12);
  for (size_t i = 0; i < targets.size(); ++i) {
    const double scale = g_operators[i].abs().max().item<double>();
    const double error = (g_fused[i] - g_operators[i]).abs().max().item<double>();
    std::printf("%s %zu: max |gradient| %.3e, max |fused - operators| %.3e\n",
                i < f_tilde.size() ? "f_tilde" : "weight", i < f_tilde.size() ? i : i - f_tilde.size(), scale,
                error);
    EXPECT_GT(scale, 1e-6) << "gradient " << i << " vanishes: the check would be vacuous";
    EXPECT_LE(error, 1e-9 * scale) << "gradient " << i;
  }
  // Not vacuous: the clip and the projection acted, so their adjoints were exercised.
  const double clipped = ((u_operators == 0) | (u_operators == 1)).to(torch::kFloat64).mean().item<double>();
  const torch::Tensor m = state.m[0].reshape({2, c.K, 3, -1});
  const double projected = ((m * m).sum(2) > 1 - 1e-9).to(torch::kFloat64).mean().item<double>();
  std::printf("clipped %.2f of u0, projected %.2f of the finest duals\n", clipped, projected);
  EXPECT_GT(clipped, 0.05);
  EXPECT_GT(projected, 0.05);
}

INSTANTIATE_TEST_SUITE_P(
    Modes, FusedSolveGradientTest,
    ::testing::Values(Case{12, 3, 8, 12, 20, false},  // the real K; rows of 20/10/5 voxels: tails
                      Case{12, 3, 8, 12, 20, true},   // exact adjoint
                      Case{5, 2, 6, 4, 14, false},    // other widths
                      Case{3, 1, 5, 7, 9, false}),    // one level, odd sizes
    caseName);

// In float (training), the same comparison holds to the float iteration's own rounding.
TEST(FusedSolve, FloatGradientsMatchTheOperators) {
  torch::manual_seed(6);
  PrimalDualNet net(PrimalDualNetOptions(12).levels(3).iterations(10).checkpoint_segment(10));
  const torch::Tensor f = torch::randn({2, 12, 8, 8, 8}) * 2.0;
  std::vector<torch::Tensor> f_tilde;
  for (const auto& t : net->encode(f)) f_tilde.push_back(t.detach().requires_grad_(true));
  const torch::Tensor weights = torch::randn({2, 12, 8, 8, 8});
  PrimalDualState state = net->initialState(f_tilde);
  for (int i = 0; i < 10; ++i) net->iterate(state, f_tilde);
  std::vector<torch::Tensor> targets(f_tilde);
  targets.push_back(net->level(0)->w1);
  targets.push_back(net->level(1)->w2);
  const auto g_operators = torch::autograd::grad({(state.u[0] * weights).sum()}, targets);
  const auto g_fused = torch::autograd::grad({(fusedSolve(*net, f_tilde) * weights).sum()}, targets);
  for (size_t i = 0; i < targets.size(); ++i) {
    const double scale = g_operators[i].abs().max().item<double>();
    EXPECT_GT(scale, 0.0);
    EXPECT_LE((g_fused[i] - g_operators[i]).abs().max().item<double>(), 1e-4 * scale) << "gradient " << i;
  }
}

// The forward pass keeps its last segment for the backward pass in pooled buffers: two solves
// held at once (as gradient accumulation does) keep their own, and a graph kept for a second
// backward pass gives the same gradients again (the record is read, not overwritten by the
// recomputation of the earlier segments).
TEST(FusedSolve, RecordsOfSolvesHeldAtOnceStayTheirOwn) {
  torch::manual_seed(8);
  PrimalDualNet net(PrimalDualNetOptions(5).levels(2).iterations(5).checkpoint_segment(2));
  net->to(torch::kFloat64);
  auto encoded = [&](const torch::Tensor& f) {
    std::vector<torch::Tensor> out;
    torch::NoGradGuard no_grad;
    for (const auto& t : net->encode(f)) out.push_back(t.detach().requires_grad_(true));
    return out;
  };
  const auto a = encoded(torch::randn({1, 5, 6, 6, 6}, torch::kFloat64) * 2.0);
  const auto b = encoded(torch::randn({1, 5, 6, 6, 6}, torch::kFloat64) * 2.0);
  const torch::Tensor weights = torch::randn({1, 5, 6, 6, 6}, torch::kFloat64);
  auto gradient = [&](const torch::Tensor& u, const std::vector<torch::Tensor>& f, bool retain) {
    return torch::autograd::grad({(u * weights).sum()}, {f[0], net->level(0)->w1}, {}, retain);
  };
  const auto alone = gradient(fusedSolve(*net, a), a, false);
  const torch::Tensor u_a = fusedSolve(*net, a);
  const torch::Tensor u_b = fusedSolve(*net, b);
  const auto b_first = gradient(u_b, b, false);
  const auto a_first = gradient(u_a, a, true);
  const auto a_again = gradient(u_a, a, false);
  PrimalDualState state = net->initialState(b);
  for (int i = 0; i < 5; ++i) net->iterate(state, b);
  const auto b_operators = gradient(state.u[0], b, false);
  for (size_t i = 0; i < alone.size(); ++i) {
    EXPECT_GT(alone[i].abs().max().item<double>(), 1e-6);
    EXPECT_TRUE(torch::equal(a_first[i], alone[i])) << "gradient " << i;
    EXPECT_TRUE(torch::equal(a_again[i], alone[i])) << "gradient " << i;
    EXPECT_LE((b_first[i] - b_operators[i]).abs().max().item<double>(),
              1e-9 * b_operators[i].abs().max().item<double>())
        << "gradient " << i;
  }
}

// The pooled segment buffers are reshaped for each solver: after a one-level solve has
// returned its buffers, a three-level one (more levels per tape, other sizes) reuses them and
// still matches autograd through the operators. (Each CTest case runs in its own process, so
// only a test that runs both solves in one process sees a buffer left by another network.)
TEST(FusedSolve, PooledBuffersServeSolversOfAnyShape) {
  torch::manual_seed(9);
  auto gradients = [](int64_t K, int64_t levels, int64_t d, bool fused) {
    PrimalDualNet net(PrimalDualNetOptions(K).levels(levels).iterations(5).checkpoint_segment(2));
    net->to(torch::kFloat64);
    std::vector<torch::Tensor> f_tilde;
    {
      torch::NoGradGuard no_grad;
      for (const auto& t : net->encode(torch::randn({1, K, d, d, d}, torch::kFloat64) * 2.0))
        f_tilde.push_back(t.detach().requires_grad_(true));
    }
    const torch::Tensor weights = torch::randn({1, K, d, d, d}, torch::kFloat64);
    torch::Tensor u;
    if (fused) {
      u = fusedSolve(*net, f_tilde);
    } else {
      PrimalDualState state = net->initialState(f_tilde);
      for (int i = 0; i < 5; ++i) net->iterate(state, f_tilde);
      u = state.u[0];
    }
    return torch::autograd::grad({(u * weights).sum()}, {f_tilde[0], net->level(0)->w1});
  };
  gradients(3, 1, 4, true);  // leaves one-level buffers in the pool
  torch::manual_seed(10);
  const auto fused = gradients(12, 3, 8, true);
  torch::manual_seed(10);
  const auto operators = gradients(12, 3, 8, false);
  for (size_t i = 0; i < fused.size(); ++i) {
    const double scale = operators[i].abs().max().item<double>();
    EXPECT_GT(scale, 1e-6);
    EXPECT_LE((fused[i] - operators[i]).abs().max().item<double>(), 1e-9 * scale) << "gradient " << i;
  }
}

// The network's forward (and so training) runs the fused solve; its gradients reach the data
// term's encoders through it.
TEST(FusedSolve, ForwardRunsItAndGradientsReachTheEncoders) {
  torch::manual_seed(7);
  PrimalDualNet net(PrimalDualNetOptions(4).levels(2).iterations(4).checkpoint_segment(2));
  const torch::Tensor f = torch::randn({1, 4, 4, 4, 4});
  const torch::Tensor p = net->forward(f);
  ASSERT_TRUE(p.grad_fn());
  p.select(1, 0).sum().backward();
  for (const auto& named : net->named_parameters())
    EXPECT_TRUE(named.value().grad().defined() && named.value().grad().abs().sum().item<double>() > 0)
        << named.key() << " got no gradient";
}

TEST(FusedPrimalDual, RejectsBatchesAndWrongLevels) {
  PrimalDualNet net(PrimalDualNetOptions(4).levels(2).iterations(1));
  torch::InferenceMode inference;
  const auto f_tilde = net->encode(torch::zeros({2, 4, 4, 4, 4}));
  EXPECT_THROW(FusedPrimalDual(*net, f_tilde), std::invalid_argument);
  EXPECT_THROW(FusedPrimalDual(*net, {f_tilde[0].slice(0, 0, 1)}), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::nn::internal
