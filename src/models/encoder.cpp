#include "models/encoder.h"

#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/container/modulelist.h>

namespace nco::model {

EncoderLayerImpl::EncoderLayerImpl(const EncoderOptions& o, bool moe) : heads_(o.heads), sparse_topk_(o.sparse_topk) {
  const int64_t d = o.embedding;
  Wq = register_module("Wq", linear_no_bias(d, d));
  Wk = register_module("Wk", linear_no_bias(d, d));
  Wv = register_module("Wv", linear_no_bias(d, d));
  multi_head_combine = register_module("multi_head_combine", torch::nn::Linear(d, d));
  norm1_ = register_module(o.norm1_name, Normalization(o.norm, d));
  if (moe) {
    moe_ = register_module(o.ffn_name, MoE(MoEOptions{d, d, o.experts, o.topk, o.ff_hidden, true}));
  } else if (o.ffn == "swiglu") {
    swiglu_ = register_module(o.ffn_name, SwiGlu(d, o.ff_hidden));
  } else {
    dense_ = register_module(o.ffn_name, FeedForward(d, o.ff_hidden));
  }
  norm2_ = register_module(o.norm2_name, Normalization(o.norm, d));
}

at::Tensor EncoderLayerImpl::forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  const auto q = reshape_by_heads(Wq(x), heads_);
  const auto k = reshape_by_heads(Wk(x), heads_);
  const auto v = reshape_by_heads(Wv(x), heads_);
  const int64_t topk = sparse_topk_ < 0 ? x.size(1) / 2 : sparse_topk_;
  const auto attention = topk > 0 ? sparse_topk_attention(q, k, v, topk) : self_attention(q, k, v, attention_arithmetic(), attention_fused_under_autograd());
  // Instance norm hands its output back transposed, so the official code's linear maps of it run
  // as one product per instance (torch's matmul does not fold that layout into one product). In
  // nco's training arithmetic (train.fast_encoder) it is laid out once, and every map of it is a
  // single product over the batch's nodes: the same function, other bits.
  const bool lay_out = attention_arithmetic() == DecoderArithmetic::Fast && attention_fused_under_autograd();
  const auto out1 = lay_out ? norm1_(x + multi_head_combine(attention)).contiguous() : norm1_(x + multi_head_combine(attention));
  const auto out2 = moe_ ? moe_(out1, aux, gen) : swiglu_ ? swiglu_(out1) : dense_(out1);
  return lay_out ? norm2_(out1 + out2).contiguous() : norm2_(out1 + out2);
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
