// The POMO-family encoder (MTPOMO, MVMoE, ReLD): depot and customer embeddings, then L
// post-norm transformer layers whose FFN is dense or a mixture of experts.
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/linear.h>

#include "models/blocks.h"
#include "models/fast_encoder.h"
#include "models/moe.h"

namespace nco::model {

struct EncoderOptions {
  int64_t embedding = 128, heads = 8, layers = 6, ff_hidden = 512;
  NormKind norm = NormKind::Instance;
  int64_t depot_features = 2, node_features = 5;
  std::vector<bool> moe_layers;  ///< per layer: MoE FFN (empty: none)
  int64_t experts = 4, topk = 2;
  std::string ffn = "relu";      ///< relu (W1, W2) or swiglu (CaDA)
  int64_t sparse_topk = 0;       ///< attention keeps the top-k scores per row: > 0 k, < 0 half the tokens (CaDA)
  /// Parameter names: the POMO family's, or CaDA's (normalization_1/2, feed_forward).
  std::string norm1_name = "addAndNormalization1", norm2_name = "addAndNormalization2", ffn_name = "feedForward";
};

class EncoderLayerImpl : public torch::nn::Module, public AttentionArithmetic {
 public:
  EncoderLayerImpl(const EncoderOptions& o, bool moe);
  at::Tensor forward(const at::Tensor& x, at::Tensor& aux, c10::optional<at::Generator> gen);

 private:
  int64_t heads_, sparse_topk_;
  torch::nn::Linear Wq{nullptr}, Wk{nullptr}, Wv{nullptr}, multi_head_combine{nullptr};
  Normalization norm1_{nullptr}, norm2_{nullptr};
  FeedForward dense_{nullptr};
  SwiGlu swiglu_{nullptr};
  MoE moe_{nullptr};
};
TORCH_MODULE(EncoderLayer);

class EncoderImpl : public torch::nn::Module {
 public:
  explicit EncoderImpl(const EncoderOptions& o);
  /// depot (B, 1, Fd), customers (B, N, Fn) -> H (B, N+1, d); adds MoE losses to `aux`; MoE
  /// gating noise (training) is drawn from `gen`.
  at::Tensor forward(const at::Tensor& depot, const at::Tensor& customers, at::Tensor& aux,
                     c10::optional<at::Generator> gen);

 private:
  torch::nn::Linear embedding_depot{nullptr}, embedding_node{nullptr};
  torch::nn::ModuleList layers{nullptr};
};
TORCH_MODULE(Encoder);

}  // namespace nco::model
