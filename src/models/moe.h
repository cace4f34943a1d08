// The sparse mixture-of-experts layer of MVMoE (docs/PROTOCOLS.md §5.3): node-level noisy top-k
// gating over E experts, the selected experts' outputs weighted by the gates, and the
// load-balancing auxiliary loss 1e-3 * (cv^2(importance) + cv^2(load)).
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>

namespace nco::model {

/// One MoE call's load-balancing statistics over its tokens: the importance (gates summed per
/// expert), the load (tokens per expert, or their expected count under the training noise) and
/// the call's coefficient. Shards of one batch sum these per call to get the batch's loss.
struct BalanceTerm {
  at::Tensor importance, load;
  double coefficient = 0.0;
};

/// coefficient * (cv²(importance) + cv²(load)): the auxiliary loss of one call.
at::Tensor balance_loss(const at::Tensor& importance, const at::Tensor& load, double coefficient);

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

  /// The gating half of forward(): x (R, input) -> gates (R, E), zero but for each row's top k,
  /// with this call's balance terms recorded as forward() records them (and the same draws).
  at::Tensor route(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen = c10::nullopt);

  /// With a sink, each call appends its BalanceTerm there instead of adding its loss to `aux`.
  void set_balance_sink(std::vector<BalanceTerm>* sink) { balance_sink_ = sink; }

  /// Expert e as the Linear it is where the experts are single linears (the decoder's), else null.
  torch::nn::LinearImpl* linear_expert(int64_t e) const;
  int64_t experts_count() const { return options_.experts; }

 private:
  at::Tensor run_expert(int64_t e, const at::Tensor& x);

  MoEOptions options_;
  at::Tensor w_gate, w_noise, mean, std;
  torch::nn::ModuleList experts{nullptr};
  std::vector<BalanceTerm>* balance_sink_ = nullptr;
};
TORCH_MODULE(MoE);

/// Points every MoE layer of `model` at `sink` (nullptr: back to adding their losses to aux).
/// The terms arrive in call order: the encoder's layers, then the decoder's steps.
void collect_balance_terms(torch::nn::Module& model, std::vector<BalanceTerm>* sink);

}  // namespace nco::model
