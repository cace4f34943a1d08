// PostLinear, the paper's other parameter-matched ablation (+33,024 at d = 128): the original
// query, and the attention output enhanced "akin to ReLD" as h_A + L2 relu(L1 h_A) (two linear
// layers with bias; ReLU as in ReLD's feed-forward, since the paper names none).
#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include "models/blocks.h"
#include "models/query/context_modules.h"
#include "models/query/node_split_linear.h"

namespace nco::model {

namespace {

class PostLinear final : public ContextModule {
 public:
  PostLinear(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names)
      : Wq_last(owner.register_module(names.concat, linear_no_bias(dim + m, dim))),
        post_linear1(owner.register_module("post_linear1", torch::nn::Linear(dim, dim))),
        post_linear2(owner.register_module("post_linear2", torch::nn::Linear(dim, dim))) {}

  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return {Wq_last(h_last, context), at::Tensor()};
  }
  void prepare_nodes(const at::Tensor& encoded) override { Wq_last.prepare(encoded); }
  QueryParts query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) override {
    return {Wq_last.at(encoded, nodes, context), at::Tensor()};
  }

  at::Tensor refine(const at::Tensor& attention_out) override {
    return attention_out + post_linear2(torch::relu(post_linear1(attention_out)));
  }

 private:
  NodeSplitLinear Wq_last;
  torch::nn::Linear post_linear1, post_linear2;
};

}  // namespace

void register_post_linear_context() {
  register_context_module({"post_linear",
                           "ablation, CARM's parameter count after the attention: h_A + L2 relu(L1 h_A), as in ReLD",
                           context_factory<PostLinear>()});
  register_strategy(
      {"fge_postlinear", "ablation: FGE with the post_linear context", AttentionMask::Unvisited, "post_linear", false, true});
}

}  // namespace nco::model
