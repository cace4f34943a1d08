#include "models/encoder.h"

#include <torch/torch.h>

namespace nco::model {

EncoderLayerImpl::EncoderLayerImpl(const EncoderOptions& o, bool moe) : heads_(o.heads) {
  const int64_t d = o.embedding;
  Wq = register_module("Wq", linear_no_bias(d, d));
  Wk = register_module("Wk", linear_no_bias(d, d));
  Wv = register_module("Wv", linear_no_bias(d, d));
  multi_head_combine = register_module("multi_head_combine", torch::nn::Linear(d, d));
  addAndNormalization1 = register_module("addAndNormalization1", AddAndNorm(o.norm, d));
  if (moe) {
    moe_ = register_module("feedForward", MoE(MoEOptions{d, d, o.experts, o.topk, o.ff_hidden, true}));
  } else {
    dense_ = register_module("feedForward", FeedForward(d, o.ff_hidden));
  }
  addAndNormalization2 = register_module("addAndNormalization2", AddAndNorm(o.norm, d));
}

at::Tensor EncoderLayerImpl::forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  const auto q = reshape_by_heads(Wq(x), heads_);
  const auto k = reshape_by_heads(Wk(x), heads_);
  const auto v = reshape_by_heads(Wv(x), heads_);
  const auto out1 = addAndNormalization1(x, multi_head_combine(multi_head_attention(q, k, v)));
  const auto out2 = moe_ ? moe_(out1, aux, gen) : dense_(out1);
  return addAndNormalization2(out1, out2);
}

EncoderImpl::EncoderImpl(const EncoderOptions& o) {
  embedding_depot = register_module("embedding_depot", torch::nn::Linear(o.depot_features, o.embedding));
  embedding_node = register_module("embedding_node", torch::nn::Linear(o.node_features, o.embedding));
  layers = register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < o.layers; ++i) {
    const bool moe = static_cast<std::size_t>(i) < o.moe_layers.size() && o.moe_layers[static_cast<std::size_t>(i)];
    layers->push_back(EncoderLayer(o, moe));
  }
}

at::Tensor EncoderImpl::forward(const at::Tensor& depot, const at::Tensor& customers, at::Tensor& aux,
                                c10::optional<at::Generator> gen) {
  auto h = torch::cat({embedding_depot(depot), embedding_node(customers)}, 1);
  for (const auto& layer : *layers) h = layer->as<EncoderLayerImpl>()->forward(h, aux, gen);
  return h;
}

}  // namespace nco::model
