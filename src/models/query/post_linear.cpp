// PostLinear, the paper's other parameter-matched ablation (+33,024 at d = 128): the original
// query, and the attention output enhanced "akin to ReLD" as h_A + L2 relu(L1 h_A) (two linear
// layers with bias; ReLU as in ReLD's feed-forward, since the paper names none).
#include <torch/torch.h>

#include "models/blocks.h"
#include "models/query/context_modules.h"

namespace nco::model {

namespace {

class PostLinear final : public ContextModule {
 public:
  PostLinear(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names)
      : Wq_last(owner.register_module(names.concat, linear_no_bias(dim + m, dim))),
        post_linear1(owner.register_module("post_linear1", torch::nn::Linear(dim, dim))),
        post_linear2(owner.register_module("post_linear2", torch::nn::Linear(dim, dim))) {}

  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return {Wq_last(torch::cat({h_last, context}, 2)), at::Tensor()};
  }

  at::Tensor refine(const at::Tensor& attention_out) override {
    return attention_out + post_linear2(torch::relu(post_linear1(attention_out)));
  }

 private:
  torch::nn::Linear Wq_last, post_linear1, post_linear2;
};

}  // namespace

std::unique_ptr<ContextModule> make_post_linear_context(torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& names) {
  return std::make_unique<PostLinear>(owner, dim, m, names);
}

}  // namespace nco::model
