// The sparse mixture-of-experts layer of MVMoE (spec/mvmoe.md §3.3): node-level noisy top-k
// gating over E experts, the selected experts' outputs weighted by the gates, and the
// load-balancing auxiliary loss 1e-3 * (cv^2(importance) + cv^2(load)).
#pragma once

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>

namespace nco::model {

struct MoEOptions {
  int64_t input = 128, output = 128;
  int64_t experts = 4, topk = 2;
  int64_t hidden = 512;        ///< MLP experts' hidden width
  bool mlp_experts = true;     ///< fc1 -> ReLU -> fc2 (encoder) or a single Linear (decoder)
  double aux_coefficient = 1e-3;
};

/// One MLP expert: fc2(relu(fc1 x)).
class ExpertMlpImpl : public torch::nn::Module {
 public:
  ExpertMlpImpl(int64_t in, int64_t hidden, int64_t out);
  at::Tensor forward(const at::Tensor& x);

 private:
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(ExpertMlp);

class MoEImpl : public torch::nn::Module {
 public:
  explicit MoEImpl(const MoEOptions& options);

  /// x (..., input) -> y (..., output); adds this call's auxiliary loss to `aux`. In training mode
  /// the gating is noisy (drawn from `gen`, or the default generator if undefined).
  at::Tensor forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen = c10::nullopt);

 private:
  at::Tensor run_expert(int64_t e, const at::Tensor& x);

  MoEOptions options_;
  at::Tensor w_gate, w_noise, mean, std;
  torch::nn::ModuleList experts{nullptr};
};
TORCH_MODULE(MoE);

}  // namespace nco::model
