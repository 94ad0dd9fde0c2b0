#include "nn/internal/fused_solve.h"

#include "nn/internal/fused_kernels.h"
#include "nn/internal/fused_primal_dual.h"
#include "nn/internal/primal_dual_net.h"

#include <algorithm>
#include <exception>
#include <stdexcept>

namespace semfuse::nn::internal {
namespace {

/// Each batch element's record of its forward run (checkpoints and last segment), held by the
/// autograd context between the forward and the backward pass.
template <typename T>
struct Records : torch::CustomClassHolder {
  std::vector<typename BasicFusedPrimalDual<T>::Record> elements;
};

/// Inputs: f̃_0 … f̃_{L−1}, then the W parameters (level order, W1 before W2). The records are
/// kept in saved_data as a capsule, the only state backward needs besides f̃ (to recompute)
/// and the module (its packed weights).
struct FusedSolve : public torch::autograd::Function<FusedSolve> {
  /// body(b, solver) for each batch element b, each with its own solver. Several elements run
  /// in parallel, one thread each: a training crop (24³) is too small for its steps to split
  /// well across threads (each step is a parallel region: ~40 per iteration).
  template <typename T, typename Body>
  static void forEachElement(PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde, Body body) {
    const int64_t N = f_tilde[0].size(0);
    const int workers = static_cast<int>(std::min<int64_t>(N, fused::threads()));
    std::vector<std::exception_ptr> errors(static_cast<size_t>(N));
#pragma omp parallel for schedule(dynamic, 1) num_threads(workers) if (workers > 1)
    for (int64_t b = 0; b < N; ++b) {
      try {
        torch::NoGradGuard no_grad;  // grad mode is thread-local: the pool's threads start with it on
        std::vector<torch::Tensor> element;
        for (const auto& t : f_tilde) element.push_back(t.detach().slice(0, b, b + 1));
        BasicFusedPrimalDual<T> solver(net, element);
        if (workers > 1) solver.setThreads(1);
        body(b, solver);
      } catch (...) {
        errors[static_cast<size_t>(b)] = std::current_exception();
      }
    }
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
  }

  template <typename T>
  static torch::Tensor run(torch::autograd::AutogradContext* ctx, PrimalDualNetImpl& net,
                           const std::vector<torch::Tensor>& f_tilde, bool record) {
    const int64_t N = f_tilde[0].size(0), iterations = net.options().iterations();
    const int64_t segment = std::max<int64_t>(1, net.options().checkpoint_segment() > 0
                                                     ? net.options().checkpoint_segment()
                                                     : iterations);
    std::vector<torch::Tensor> u0(static_cast<size_t>(N));
    auto records = c10::make_intrusive<Records<T>>();
    records->elements.resize(static_cast<size_t>(N));
    forEachElement<T>(net, f_tilde, [&](int64_t b, BasicFusedPrimalDual<T>& solver) {
      if (record) {
        records->elements[static_cast<size_t>(b)] = solver.run(iterations, segment);
      } else {
        for (int64_t i = 0; i < iterations; ++i) solver.iterate();
      }
      u0[static_cast<size_t>(b)] = solver.finestPrimal();
    });
    if (record) {
      ctx->saved_data["records"] = c10::IValue::make_capsule(std::move(records));
      ctx->saved_data["segment"] = segment;
    }
    return N == 1 ? u0[0] : torch::cat(u0);
  }

  static torch::autograd::variable_list forward(torch::autograd::AutogradContext* ctx, PrimalDualNetImpl* net,
                                                bool record, at::TensorList inputs) {
    const int64_t L = net->options().levels();
    const std::vector<torch::Tensor> f_tilde(inputs.begin(), inputs.begin() + L);
    // A raw pointer (saved_data holds IValues only): the module outlives backward() in training,
    // where the graph also references its parameters.
    ctx->saved_data["net"] = reinterpret_cast<int64_t>(net);
    if (record) ctx->save_for_backward(f_tilde);
    const bool is_double = f_tilde[0].scalar_type() == torch::kFloat64;
    return {is_double ? run<double>(ctx, *net, f_tilde, record) : run<float>(ctx, *net, f_tilde, record)};
  }

  template <typename T>
  static torch::autograd::variable_list reverse(torch::autograd::AutogradContext* ctx, PrimalDualNetImpl& net,
                                                const torch::Tensor& grad) {
    const int64_t L = net.options().levels(), iterations = net.options().iterations();
    const int64_t segment = ctx->saved_data["segment"].toInt();
    const std::vector<torch::Tensor> f_tilde = ctx->get_saved_variables();
    const auto records = c10::static_intrusive_pointer_cast<Records<T>>(ctx->saved_data["records"].toCapsule());
    const int64_t N = f_tilde[0].size(0);
    std::vector<typename BasicFusedPrimalDual<T>::Gradients> g(static_cast<size_t>(N));
    forEachElement<T>(net, f_tilde, [&](int64_t b, BasicFusedPrimalDual<T>& solver) {
      g[static_cast<size_t>(b)] =
          solver.backward(records->elements[static_cast<size_t>(b)], iterations, segment, grad.slice(0, b, b + 1));
    });
    std::vector<std::vector<torch::Tensor>> g_f(static_cast<size_t>(L));
    std::vector<torch::Tensor> g_w1(static_cast<size_t>(L)), g_w2(static_cast<size_t>(L));
    auto add = [](torch::Tensor& sum, const torch::Tensor& v) {
      if (v.defined()) sum = sum.defined() ? sum + v : v;
    };
    for (int64_t b = 0; b < N; ++b)
      for (int64_t l = 0; l < L; ++l) {
        const auto& e = g[static_cast<size_t>(b)];
        g_f[static_cast<size_t>(l)].push_back(e.f_tilde[static_cast<size_t>(l)]);
        add(g_w1[static_cast<size_t>(l)], e.w1[static_cast<size_t>(l)]);
        add(g_w2[static_cast<size_t>(l)], e.w2[static_cast<size_t>(l)]);
      }
    // None for (net, record), then f̃ per level and the parameters in input order.
    torch::autograd::variable_list result{torch::Tensor(), torch::Tensor()};
    for (int64_t l = 0; l < L; ++l) result.push_back(torch::cat(g_f[static_cast<size_t>(l)]));
    for (int64_t l = 0; l < L; ++l) {
      result.push_back(g_w1[static_cast<size_t>(l)]);
      if (net.level(l)->w2.defined()) result.push_back(g_w2[static_cast<size_t>(l)]);
    }
    return result;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_out) {
    auto* net = reinterpret_cast<PrimalDualNetImpl*>(ctx->saved_data["net"].toInt());
    const torch::Tensor grad = grad_out[0];
    if (grad.scalar_type() == torch::kFloat64) return reverse<double>(ctx, *net, grad);
    return reverse<float>(ctx, *net, grad.to(torch::kFloat32));
  }
};

}  // namespace

bool fusedSolveSupports(const PrimalDualNetImpl& net, const torch::Tensor& f_tilde0) {
  return FusedPrimalDual::supports(net.options().num_labels()) && f_tilde0.device().is_cpu() &&
         (f_tilde0.scalar_type() == torch::kFloat32 || f_tilde0.scalar_type() == torch::kFloat64);
}

torch::Tensor fusedSolve(PrimalDualNetImpl& net, const std::vector<torch::Tensor>& f_tilde) {
  const int64_t L = net.options().levels();
  if (static_cast<int64_t>(f_tilde.size()) != L)
    throw std::invalid_argument("fusedSolve: expected " + std::to_string(L) + " encoded levels");
  std::vector<torch::Tensor> inputs(f_tilde.begin(), f_tilde.end());
  bool record = false;
  for (int64_t l = 0; l < L; ++l) {
    inputs.push_back(net.level(l)->w1);
    if (net.level(l)->w2.defined()) inputs.push_back(net.level(l)->w2);
  }
  if (torch::GradMode::is_enabled())
    for (const auto& t : inputs) record = record || t.requires_grad();
  return FusedSolve::apply(&net, record, at::TensorList(inputs))[0];
}

}  // namespace semfuse::nn::internal
