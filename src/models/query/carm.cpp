// CARM, constraint-aware residual modulation (the paper; docs/PROTOCOLS.md §6.2):
//   h_M = W_C h_C ⊙ (1 + W_γ C_t) + W_β C_t   (W_C: d+m -> d, W_γ, W_β: m -> d, all with bias)
//   q   = W_Q h_M                           (d -> d, no bias; replaces the (d+m) -> d W_q)
// and h_M is added to the attention output. With d = 128, m = 4 this adds exactly 17,792
// parameters (the paper's 17.79K).
#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include "models/blocks.h"
#include "models/query/context_modules.h"
#include "models/query/node_split_linear.h"

namespace nco::model {

namespace {

class Carm final : public ContextModule {
 public:
  Carm(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names)
      : carm_Wc(owner.register_module("carm_Wc", torch::nn::Linear(dim + m, dim))),
        carm_Wgamma(owner.register_module("carm_Wgamma", torch::nn::Linear(m, dim))),
        carm_Wbeta(owner.register_module("carm_Wbeta", torch::nn::Linear(m, dim))),
        Wq(owner.register_module(names.projected, linear_no_bias(dim, dim))) {}

  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return modulate(carm_Wc(h_last, context), context);
  }
  void prepare_nodes(const at::Tensor& encoded) override { carm_Wc.prepare(encoded); }
  QueryParts query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) override {
    return modulate(carm_Wc.at(encoded, nodes, context), context);
  }

 private:
  QueryParts modulate(const at::Tensor& projected, const at::Tensor& context) {
    const auto modulated = projected * (1 + carm_Wgamma(context)) + carm_Wbeta(context);
    return {Wq(modulated), modulated};
  }

  NodeSplitLinear carm_Wc;
  torch::nn::Linear carm_Wgamma, carm_Wbeta, Wq;
};

}  // namespace

void register_carm_context() {
  register_context_module(
      {"carm", "constraint-aware modulation of [h_last, C_t] by C_t (FiLM), with a residual", context_factory<Carm>()});
  register_strategy({"carm", "FGE with the carm context (the paper's proposal)", AttentionMask::Unvisited, "carm"});
  register_strategy({"pre_carm", "ablation: CARM under the PRE mask", AttentionMask::Feasible, "carm", false, true});
}

}  // namespace nco::model
