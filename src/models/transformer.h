// The RL4CO / RouteFinder transformer encoder: packed-QKV multi-head attention with biases,
// pre-norm (RF-TE: RMSNorm + SwiGLU + a final norm) or post-norm blocks (RouteFinder's MTPOMO and
// MVMoE baselines: instance norm + ReLU MLP or MoE). Names follow RouteFinder's state dict
// (encoder.layers.i.norm_attn.normalizer.weight, .attention.Wqkv, .ffn.l1, ...).
#pragma once

#include <string>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/linear.h>

#include "models/blocks.h"
#include "models/fast_encoder.h"
#include "models/moe.h"

namespace nco::model {

struct TransformerOptions {
  int64_t embedding = 128, heads = 8, layers = 6, ff_hidden = 512;
  NormKind norm = NormKind::Rms;
  bool prenorm = true;     ///< x + f(norm(x)) (RF-TE) or norm(x + f(x)) (RL4CO's POMO family)
  bool final_norm = true;  ///< a norm after the last block (RF-TE)
  std::string ffn = "swiglu";  ///< swiglu | mlp | moe
  int64_t experts = 4, topk = 2;
};

/// RL4CO's MultiHeadAttention: one Linear(d -> 3d) split [Q | K | V], scaled dot-product per
/// head, out_proj; both with bias.
class PackedAttentionImpl : public torch::nn::Module, public AttentionArithmetic {
 public:
  PackedAttentionImpl(int64_t dim, int64_t heads);
  at::Tensor forward(const at::Tensor& x);

 private:
  int64_t heads_;
  torch::nn::Linear Wqkv{nullptr}, out_proj{nullptr};
};
TORCH_MODULE(PackedAttention);

/// RL4CO's MLP feed-forward: lins.1(relu(lins.0 x)), with biases.
class LinsMlpImpl : public torch::nn::Module {
 public:
  LinsMlpImpl(int64_t dim, int64_t hidden);
  at::Tensor forward(const at::Tensor& x);

 private:
  torch::nn::ModuleList lins{nullptr};
};
TORCH_MODULE(LinsMlp);

class TransformerBlockImpl : public torch::nn::Module {
 public:
  explicit TransformerBlockImpl(const TransformerOptions& o);
  at::Tensor forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen);

 private:
  at::Tensor feed_forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen);

  bool prenorm_;
  Normalization norm_attn{nullptr}, norm_ffn{nullptr};
  PackedAttention attention{nullptr};
  SwiGlu swiglu_{nullptr};
  LinsMlp mlp_{nullptr};
  MoE moe_{nullptr};
};
TORCH_MODULE(TransformerBlock);

/// The blocks and the optional final norm; registers "layers" and "post_layers_norm" on `owner`.
class TransformerStack {
 public:
  TransformerStack(torch::nn::Module& owner, const TransformerOptions& o);
  at::Tensor forward(at::Tensor x, at::Tensor& aux, c10::optional<at::Generator> gen);

 private:
  torch::nn::ModuleList layers_;
  Normalization final_{nullptr};
};

}  // namespace nco::model
