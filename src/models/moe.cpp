#include "models/moe.h"

#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/container/modulelist.h>

#include <cmath>

namespace nco::model {

namespace {

// Coefficient of variation squared, the balance measure of both loss terms.
at::Tensor cv_squared(const at::Tensor& x) {
  if (x.size(0) == 1) return torch::zeros({1}, x.options());
  return x.to(torch::kFloat32).var() / (x.to(torch::kFloat32).mean().pow(2) + 1e-10);
}

// P(expert in the top k) under the gating noise, for the differentiable load estimate.
at::Tensor prob_in_top_k(const at::Tensor& clean, const at::Tensor& noisy, const at::Tensor& noise_std,
                         const at::Tensor& noisy_top, int64_t k, const at::Tensor& mean, const at::Tensor& std) {
  const int64_t batch = clean.size(0), m = noisy_top.size(1);
  const auto flat = noisy_top.flatten();
  const auto positions_in = torch::arange(batch, torch::kLong) * m + k;
  const auto threshold_in = flat.gather(0, positions_in).unsqueeze(1);
  const auto is_in = noisy > threshold_in;
  const auto threshold_out = flat.gather(0, positions_in - 1).unsqueeze(1);
  const auto cdf = [&](const at::Tensor& v) { return 0.5 * (1 + torch::erf((v - mean) * std.reciprocal() / std::sqrt(2.0))); };
  return torch::where(is_in, cdf((clean - threshold_in) / noise_std), cdf((clean - threshold_out) / noise_std));
}

}  // namespace

at::Tensor balance_loss(const at::Tensor& importance, const at::Tensor& load, double coefficient) {
  return (cv_squared(importance) + cv_squared(load)) * coefficient;
}

void collect_balance_terms(torch::nn::Module& model, std::vector<BalanceTerm>* sink) {
  for (const auto& m : model.modules(/*include_self=*/true)) {
    if (auto* moe = dynamic_cast<MoEImpl*>(m.get())) moe->set_balance_sink(sink);
  }
}

ExpertMlpImpl::ExpertMlpImpl(int64_t in, int64_t hidden, int64_t out) {
  fc1 = register_module("fc1", torch::nn::Linear(in, hidden));
  fc2 = register_module("fc2", torch::nn::Linear(hidden, out));
}

at::Tensor ExpertMlpImpl::forward(const at::Tensor& x) { return fc2(torch::relu(fc1(x))); }

MoEImpl::MoEImpl(const MoEOptions& options) : options_(options) {
  // Zero-initialised gates (node-level input_choice), and the Normal(mean, std) buffers the
  // official module keeps in its state dict.
  w_gate = register_parameter("w_gate", torch::zeros({options.input, options.experts}));
  w_noise = register_parameter("w_noise", torch::zeros({options.input, options.experts}));
  mean = register_buffer("mean", torch::zeros({1}));
  std = register_buffer("std", torch::ones({1}));
  experts = register_module("experts", torch::nn::ModuleList());
  for (int64_t e = 0; e < options.experts; ++e) {
    if (options.mlp_experts) {
      experts->push_back(ExpertMlp(options.input, options.hidden, options.output));
    } else {
      experts->push_back(torch::nn::Linear(options.input, options.output));
    }
  }
}

at::Tensor MoEImpl::run_expert(int64_t e, const at::Tensor& x) {
  if (options_.mlp_experts) return experts[static_cast<std::size_t>(e)]->as<ExpertMlpImpl>()->forward(x);
  return experts[static_cast<std::size_t>(e)]->as<torch::nn::LinearImpl>()->forward(x);
}

torch::nn::LinearImpl* MoEImpl::linear_expert(int64_t e) const {
  if (options_.mlp_experts) return nullptr;
  return experts->ptr(static_cast<std::size_t>(e))->as<torch::nn::LinearImpl>();
}

at::Tensor MoEImpl::route(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  const int64_t k = options_.topk, e_count = options_.experts;

  const auto clean = torch::matmul(x, w_gate);
  at::Tensor logits = clean, noisy, noise_std;
  if (is_training()) {
    noise_std = torch::softplus(torch::matmul(x, w_noise)) + 1e-2;
    noisy = clean + torch::randn(clean.sizes(), gen, clean.options()) * noise_std;
    logits = noisy;
  }
  const auto [top_values, top_indices] = logits.topk(std::min(k + 1, e_count), 1);
  const auto top_k_gates = torch::softmax(top_values.slice(1, 0, k) / 1.0, 1);
  const auto gates = torch::zeros_like(logits).scatter(1, top_indices.slice(1, 0, k), top_k_gates);
  const auto load = (is_training() && k < e_count)
                        ? prob_in_top_k(clean, noisy, noise_std, top_values, k, mean, std).sum(0)
                        : (gates > 0).sum(0).to(torch::kFloat32);
  if (balance_sink_) {
    balance_sink_->push_back({gates.sum(0), load, options_.aux_coefficient});
  } else {
    const auto loss = balance_loss(gates.sum(0), load, options_.aux_coefficient);
    aux = aux.defined() ? aux + loss : loss;
  }
  return gates;
}

at::Tensor MoEImpl::forward(const at::Tensor& input, at::Tensor& aux, c10::optional<at::Generator> gen) {
  std::vector<int64_t> out_shape(input.sizes().begin(), input.sizes().end());
  out_shape.back() = options_.output;
  const auto x = input.reshape({-1, options_.input});
  const auto gates = route(x, aux, std::move(gen));

  // Each token through its selected experts only, weighted by its gate, summed in ascending
  // expert order from zeros (as the official sparse dispatcher does).
  auto combined = torch::zeros({x.size(0), options_.output}, x.options());
  for (int64_t e = 0; e < options_.experts; ++e) {
    const auto column = gates.select(1, e);
    const auto rows = torch::nonzero(column > 0).view({-1});
    if (rows.numel() == 0) continue;
    const auto out = run_expert(e, x.index_select(0, rows)) * column.index_select(0, rows).unsqueeze(1);
    combined = combined.index_add(0, rows, out);
  }
  // The official combine replaces exact zeros by numpy's float eps.
  combined = combined.masked_fill(combined == 0, 2.220446049250313e-16);
  return combined.reshape(out_shape);
}

}  // namespace nco::model
