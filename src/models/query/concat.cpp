// The original query of MTPOMO / MVMoE / ReLD: q = W_q [h_last, C_t], W_q without bias.
#include <torch/types.h>
#include <torch/nn/module.h>

#include "models/blocks.h"
#include "models/query/context_modules.h"
#include "models/query/node_split_linear.h"

namespace nco::model {

namespace {

class Concat final : public ContextModule {
 public:
  Concat(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names)
      : Wq_last(owner.register_module(names.concat, linear_no_bias(dim + m, dim))) {}

  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return {Wq_last(h_last, context), at::Tensor()};
  }
  void prepare_nodes(const at::Tensor& encoded) override { Wq_last.prepare(encoded); }
  QueryParts query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) override {
    return {Wq_last.at(encoded, nodes, context), at::Tensor()};
  }
  bool passes_attention_through() const override { return true; }

 private:
  NodeSplitLinear Wq_last;
};

}  // namespace

void register_concat_context() {
  register_context_module({"concat", "the original query W_q [h_last, C_t]", context_factory<Concat>()});
  register_strategy({"pre", "the original solvers: the glimpse attends to the feasible unvisited nodes",
                     AttentionMask::Feasible, "concat", true, false});
  register_strategy({"fge", "the glimpse attends to every unvisited node; the final probability masks infeasible ones",
                     AttentionMask::Unvisited, "concat"});
}

}  // namespace nco::model
