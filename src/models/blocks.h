// Building blocks of the POMO-family models (MTPOMO, MVMoE, ReLD), written as the official
// Python code computes them, operation for operation, so that the same weights give the same
// numbers: multi-head attention, add & norm, the ReLU feed-forward.
//
// Module and parameter names are the official ones (docs/PROTOCOLS.md §5.1), so official state
// dicts map onto these modules name for name.
#pragma once

#include <string>

#include <torch/nn/module.h>
#include <torch/nn/functional/batchnorm.h>  // batchnorm.h uses it without including it
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/functional/instancenorm.h>  // instancenorm.h uses it without including it
#include <torch/nn/modules/instancenorm.h>
#include <torch/nn/modules/linear.h>

namespace nco::model {

/// (B, n, H*d) -> (B, H, n, d): head h owns channels [d*h, d*h + d).
at::Tensor reshape_by_heads(const at::Tensor& x, int64_t heads);

/// softmax(q k^T / sqrt(d) + mask) v over keys, heads concatenated back: q (B, H, n, d),
/// k and v (B, H, m, d), `additive_mask` (B, n, m) of 0 / -inf or undefined. Returns (B, n, H*d).
at::Tensor multi_head_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                const at::Tensor& additive_mask = at::Tensor());

/// The embeddings (B, P, d) of `nodes` (B, P) int64 in `encoded` (B, N+1, d): what the official
/// code's gather gives, as one row copy per trajectory (the gather with an index expanded over d
/// was a measured 6 % of a decoding step).
at::Tensor embeddings_at(const at::Tensor& encoded, const at::Tensor& nodes);
/// Its two halves: the flat row of each of `nodes` (B, P) in a (B, N+1, d) table seen as
/// (B (N+1), d), i.e. b (N+1) + node, as (B P) int64; and those rows of `table`, as (B, P, d).
at::Tensor flat_node_rows(const at::Tensor& nodes, int64_t nodes_per_instance);
at::Tensor rows_at(const at::Tensor& table, const at::Tensor& flat_rows, int64_t per_instance);

/// 0 where `allowed`, -inf elsewhere (the official float masks).
at::Tensor additive_mask(const at::Tensor& allowed);

enum class NormKind { Instance, Batch, Rms, None };
NormKind parse_norm(const std::string& name);

/// RMSNorm over the feature axis: x / sqrt(mean(x^2) + eps) * weight (no bias, no centring),
/// computed in float32, as RouteFinder's and CaDA's encoders use it.
class RmsNormImpl : public torch::nn::Module {
 public:
  explicit RmsNormImpl(int64_t dim, double eps = 1e-5);
  at::Tensor forward(const at::Tensor& x);

 private:
  double eps_;
  at::Tensor weight;
};
TORCH_MODULE(RmsNorm);

/// A normalisation layer of the kind the config names, held as a child called `child` (the
/// official codebases call it "norm" (POMO family, CaDA) or "normalizer" (RL4CO)). Instance norm
/// normalises each channel over the nodes of an instance (depot included), batch norm over every
/// node of the batch, RMS norm each node over its features; none passes through.
class NormalizationImpl : public torch::nn::Module {
 public:
  NormalizationImpl(NormKind kind, int64_t dim, const std::string& child = "norm");
  at::Tensor forward(const at::Tensor& x);

 private:
  NormKind kind_;
  torch::nn::InstanceNorm1d instance_{nullptr};
  torch::nn::BatchNorm1d batch_{nullptr};
  RmsNorm rms_{nullptr};
};
TORCH_MODULE(Normalization);

/// W2(relu(W1 x)), both with bias.
class FeedForwardImpl : public torch::nn::Module {
 public:
  FeedForwardImpl(int64_t dim, int64_t hidden);
  at::Tensor forward(const at::Tensor& x);

 private:
  torch::nn::Linear W1{nullptr}, W2{nullptr};
};
TORCH_MODULE(FeedForward);

/// l3(silu(l1 x) * l2 x), three bias-free layers (RouteFinder's ParallelGatedMLP, CaDA's FFN).
class SwiGluImpl : public torch::nn::Module {
 public:
  SwiGluImpl(int64_t dim, int64_t hidden);
  at::Tensor forward(const at::Tensor& x);

 private:
  torch::nn::Linear l1{nullptr}, l2{nullptr}, l3{nullptr};
};
TORCH_MODULE(SwiGlu);

/// A Linear layer without bias (the official Wq/Wk/Wv and pointer projections).
torch::nn::Linear linear_no_bias(int64_t in, int64_t out);

/// Attention that keeps, per query row, only the `k` largest scores (the rest -inf before the
/// softmax): CaDA's sparse branch. q (B, H, n, d), k and v (B, H, m, d) -> (B, n, H*d).
at::Tensor sparse_topk_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, int64_t topk);

}  // namespace nco::model
