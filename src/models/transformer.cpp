#include "models/transformer.h"

#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/container/modulelist.h>

#include "core/error.h"

namespace nco::model {

PackedAttentionImpl::PackedAttentionImpl(int64_t dim, int64_t heads) : heads_(heads) {
  Wqkv = register_module("Wqkv", torch::nn::Linear(dim, 3 * dim));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
}

at::Tensor PackedAttentionImpl::forward(const at::Tensor& x) {
  const auto qkv = Wqkv(x).chunk(3, -1);
  const auto q = reshape_by_heads(qkv[0], heads_), k = reshape_by_heads(qkv[1], heads_), v = reshape_by_heads(qkv[2], heads_);
  return out_proj(self_attention(q, k, v, attention_arithmetic(), attention_fused_under_autograd()));
}

LinsMlpImpl::LinsMlpImpl(int64_t dim, int64_t hidden) {
  lins = register_module("lins", torch::nn::ModuleList(torch::nn::Linear(dim, hidden), torch::nn::Linear(hidden, dim)));
}

at::Tensor LinsMlpImpl::forward(const at::Tensor& x) {
  return lins[1]->as<torch::nn::LinearImpl>()->forward(torch::relu(lins[0]->as<torch::nn::LinearImpl>()->forward(x)));
}

TransformerBlockImpl::TransformerBlockImpl(const TransformerOptions& o) : prenorm_(o.prenorm) {
  const int64_t d = o.embedding;
  norm_attn = register_module("norm_attn", Normalization(o.norm, d, "normalizer"));
  attention = register_module("attention", PackedAttention(d, o.heads));
  norm_ffn = register_module("norm_ffn", Normalization(o.norm, d, "normalizer"));
  if (o.ffn == "swiglu") {
    swiglu_ = register_module("ffn", SwiGlu(d, o.ff_hidden));
  } else if (o.ffn == "mlp") {
    mlp_ = register_module("ffn", LinsMlp(d, o.ff_hidden));
  } else if (o.ffn == "moe") {
    moe_ = register_module("ffn", MoE(MoEOptions{d, d, o.experts, o.topk, o.ff_hidden, true}));
  } else {
    throw ConfigError("unknown transformer feed-forward '" + o.ffn + "': expected swiglu, mlp or moe");
  }
}

at::Tensor TransformerBlockImpl::feed_forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  if (swiglu_) return swiglu_(x);
  if (mlp_) return mlp_(x);
  return moe_(x, aux, gen);
}

at::Tensor TransformerBlockImpl::forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  if (prenorm_) {
    const auto h = x + attention(norm_attn(x));
    return h + feed_forward(norm_ffn(h), aux, gen);
  }
  const auto h = norm_attn(x + attention(x));
  return norm_ffn(h + feed_forward(h, aux, gen));
}

TransformerStack::TransformerStack(torch::nn::Module& owner, const TransformerOptions& o) {
  layers_ = owner.register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < o.layers; ++i) layers_->push_back(TransformerBlock(o));
  if (o.final_norm) final_ = owner.register_module("post_layers_norm", Normalization(o.norm, o.embedding, "normalizer"));
}

at::Tensor TransformerStack::forward(at::Tensor x, at::Tensor& aux, c10::optional<at::Generator> gen) {
  for (const auto& layer : *layers_) x = layer->as<TransformerBlockImpl>()->forward(x, aux, gen);
  return final_ ? final_(x) : x;
}

}  // namespace nco::model
