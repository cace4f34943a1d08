// PreLinear, the paper's parameter-matched ablation of CARM (+33,024 at d = 128, m = 4):
// h_P = L2 L1 h_C (two linear layers with bias, no activation: "two-layer linear projections"),
// q = W_Q h_P (d -> d, no bias), and h_P added to the attention output like CARM's h_M.
#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include "models/blocks.h"
#include "models/query/context_modules.h"
#include "models/query/node_split_linear.h"

namespace nco::model {

namespace {

class PreLinear final : public ContextModule {
 public:
  PreLinear(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names)
      : pre_linear1(owner.register_module("pre_linear1", torch::nn::Linear(dim + m, dim))),
        pre_linear2(owner.register_module("pre_linear2", torch::nn::Linear(dim, dim))),
        Wq(owner.register_module(names.projected, linear_no_bias(dim, dim))) {}

  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return project(pre_linear1(h_last, context));
  }
  void prepare_nodes(const at::Tensor& encoded) override { pre_linear1.prepare(encoded); }
  QueryParts query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) override {
    return project(pre_linear1.at(encoded, nodes, context));
  }

 private:
  QueryParts project(const at::Tensor& first) {
    const auto enhanced = pre_linear2(first);
    return {Wq(enhanced), enhanced};
  }

  NodeSplitLinear pre_linear1;
  torch::nn::Linear pre_linear2, Wq;
};

}  // namespace

void register_pre_linear_context() {
  register_context_module({"pre_linear",
                           "ablation, CARM's parameters without its modulation: two linear layers before the query, "
                           "added to the attention output",
                           context_factory<PreLinear>()});
  register_strategy(
      {"fge_prelinear", "ablation: FGE with the pre_linear context", AttentionMask::Unvisited, "pre_linear", false, true});
}

}  // namespace nco::model
