#include "models/blocks.h"

#include <torch/types.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/functional/instancenorm.h>  // instancenorm.h uses it without including it
#include <torch/nn/modules/instancenorm.h>
#include <torch/nn/functional/batchnorm.h>  // batchnorm.h uses it without including it
#include <torch/nn/modules/batchnorm.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/error.h"
#include "core/strings.h"

namespace nco::model {

at::Tensor reshape_by_heads(const at::Tensor& x, int64_t heads) {
  return x.reshape({x.size(0), x.size(1), heads, -1}).transpose(1, 2);
}

at::Tensor multi_head_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                const at::Tensor& additive_mask) {
  const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3), m = k.size(2);
  // The official code divides by the float32 tensor sqrt(d); for d = 16 that is exactly 4.
  const auto scale = torch::sqrt(torch::tensor(static_cast<float>(d)));
  auto scores = torch::matmul(q, k.transpose(2, 3)) / scale;
  if (additive_mask.defined()) scores = scores + additive_mask.unsqueeze(1).expand({b, h, n, m});
  const auto weights = torch::softmax(scores, 3);
  return torch::matmul(weights, v).transpose(1, 2).reshape({b, n, h * d});
}

at::Tensor flat_node_rows(const at::Tensor& nodes, int64_t nodes_per_instance) {
  return (nodes + torch::arange(nodes.size(0), nodes.options()).mul_(nodes_per_instance).unsqueeze(1)).view(-1);
}

at::Tensor rows_at(const at::Tensor& table, const at::Tensor& flat_rows, int64_t per_instance) {
  const int64_t b = table.size(0), d = table.size(2);
  return table.reshape({b * table.size(1), d}).index_select(0, flat_rows).view({b, per_instance, d});
}

at::Tensor embeddings_at(const at::Tensor& encoded, const at::Tensor& nodes) {
  return rows_at(encoded, flat_node_rows(nodes, encoded.size(1)), nodes.size(1));
}

at::Tensor additive_mask(const at::Tensor& allowed) {
  if (allowed.scalar_type() != at::kBool || !allowed.is_contiguous()) {
    return torch::zeros(allowed.sizes(), torch::kFloat32).masked_fill_(~allowed, -INFINITY);
  }
  // One pass instead of zeros, a negation and a fill (three over B P (N+1) at every step).
  auto out = at::empty(allowed.sizes(), allowed.options().dtype(at::kFloat));
  static_assert(sizeof(bool) == 1 && sizeof(float) == sizeof(uint32_t), "bool tensors hold bytes of 0 or 1");
  const auto* a = reinterpret_cast<const uint8_t*>(allowed.data_ptr<bool>());
  float* o = out.data_ptr<float>();
  const int64_t n = allowed.numel();
  // The select as integer arithmetic, (a - 1) & bits(-inf): 0 for 1, -inf for 0. Blocks of a fixed
  // count, so that the compiler's cheapest vectorisation (this unit's -O2) takes them; the scalar
  // select it leaves alone was 2 % of a training step.
  constexpr uint32_t minus_infinity = 0xff800000u;
  constexpr int64_t block = 16;
  uint32_t bits[block];
  int64_t i = 0;
  for (; i + block <= n; i += block) {
    for (int64_t j = 0; j < block; ++j) bits[j] = (static_cast<uint32_t>(a[i + j]) - 1u) & minus_infinity;
    std::memcpy(o + i, bits, sizeof(bits));
  }
  for (; i < n; ++i) o[i] = a[i] != 0 ? 0.0f : -INFINITY;
  return out;
}

NormKind parse_norm(const std::string& name) {
  if (name == "instance") return NormKind::Instance;
  if (name == "batch") return NormKind::Batch;
  if (name == "rms") return NormKind::Rms;
  if (name == "none") return NormKind::None;
  throw ConfigError("unknown norm '" + name + "': expected instance, batch, rms or none" +
                    did_you_mean(name, {"instance", "batch", "rms", "none"}));
}

RmsNormImpl::RmsNormImpl(int64_t dim, double eps) : eps_(eps) { weight = register_parameter("weight", torch::ones({dim})); }

at::Tensor RmsNormImpl::forward(const at::Tensor& x) {
  const auto x32 = x.to(torch::kFloat32);
  return (x32 * torch::rsqrt(x32.pow(2).mean(-1, true) + eps_)).to(x.scalar_type()) * weight;
}

NormalizationImpl::NormalizationImpl(NormKind kind, int64_t dim, const std::string& child) : kind_(kind) {
  if (kind == NormKind::Instance) {
    instance_ = register_module(
        child, torch::nn::InstanceNorm1d(torch::nn::InstanceNorm1dOptions(dim).affine(true).track_running_stats(false)));
  } else if (kind == NormKind::Batch) {
    batch_ = register_module(
        child, torch::nn::BatchNorm1d(torch::nn::BatchNorm1dOptions(dim).affine(true).track_running_stats(true)));
  } else if (kind == NormKind::Rms) {
    rms_ = register_module(child, RmsNorm(dim));
  }
}

at::Tensor NormalizationImpl::forward(const at::Tensor& x) {
  switch (kind_) {
    case NormKind::Instance: return instance_(x.transpose(1, 2)).transpose(1, 2);
    case NormKind::Batch: return batch_(x.reshape({-1, x.size(2)})).reshape(x.sizes());
    case NormKind::Rms: return rms_(x);
    case NormKind::None: return x;
  }
  return x;
}

FeedForwardImpl::FeedForwardImpl(int64_t dim, int64_t hidden) {
  W1 = register_module("W1", torch::nn::Linear(dim, hidden));
  W2 = register_module("W2", torch::nn::Linear(hidden, dim));
}

at::Tensor FeedForwardImpl::forward(const at::Tensor& x) { return W2(torch::relu(W1(x))); }

SwiGluImpl::SwiGluImpl(int64_t dim, int64_t hidden) {
  l1 = register_module("l1", linear_no_bias(dim, hidden));
  l2 = register_module("l2", linear_no_bias(dim, hidden));
  l3 = register_module("l3", linear_no_bias(hidden, dim));
}

at::Tensor SwiGluImpl::forward(const at::Tensor& x) { return l3(torch::silu(l1(x)) * l2(x)); }

at::Tensor sparse_topk_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, int64_t topk) {
  const int64_t b = q.size(0), h = q.size(1), n = q.size(2), d = q.size(3);
  const auto scores = torch::matmul(q, k.transpose(2, 3)) / std::sqrt(static_cast<double>(d));
  const auto [values, indices] = scores.topk(std::min(topk, scores.size(3)), 3);
  const auto sparse = torch::full_like(scores, -INFINITY).scatter(3, indices, values);
  return torch::matmul(torch::softmax(sparse, 3), v).transpose(1, 2).reshape({b, n, h * d});
}

torch::nn::Linear linear_no_bias(int64_t in, int64_t out) {
  return torch::nn::Linear(torch::nn::LinearOptions(in, out).bias(false));
}

}  // namespace nco::model
