// The encoders' self-attention in nco's fused glimpse kernel (kernels/fast_attention.h): without a
// mask, softmax(q k^T / 4) v per head of 16 is the glimpse with every node visible, the nodes
// being both the queries and the keys. Under DecoderArithmetic::Fast and without autograd it
// replaces ATen's batched products (one BLAS call per instance and head, each 16 deep) and the
// softmax between them; the result is the same function to float round-off, other bits
// (tests/models/test_fast_attention.cpp). Every other case runs the official multi_head_attention.
#pragma once

#include <ATen/core/Tensor.h>

#include <torch/nn/module.h>

#include "models/arithmetic.h"
#include "models/kernels/fast_attention.h"

namespace nco::model {

/// softmax(q k^T / 4) v with q, k, v (B, H, N, 16), unit stride in d (what reshape_by_heads
/// gives); returns (B, N, H*16), or an undefined tensor where the kernels do not apply (none at
/// the active instruction set, another head width, other types). `with`: one instruction set's
/// kernels instead of the active ones.
at::Tensor fast_multi_head_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v,
                                     const kernels::FastAttentionKernels* with = nullptr);

/// The encoders' unmasked self-attention in `arithmetic`: fast_multi_head_attention where it is
/// Fast, no gradient is recorded and the kernels apply; multi_head_attention (the official bits)
/// otherwise.
at::Tensor self_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, DecoderArithmetic arithmetic);

/// A module whose self-attention can run in another arithmetic (the encoder layers).
class AttentionArithmetic {
 public:
  virtual ~AttentionArithmetic() = default;
  void set_attention_arithmetic(DecoderArithmetic arithmetic) { attention_arithmetic_ = arithmetic; }
  DecoderArithmetic attention_arithmetic() const { return attention_arithmetic_; }

 private:
  DecoderArithmetic attention_arithmetic_ = DecoderArithmetic::Official;
};

/// Sets `arithmetic` on every module of `model` (itself included) that is an AttentionArithmetic.
void set_attention_arithmetic(torch::nn::Module& model, DecoderArithmetic arithmetic);

}  // namespace nco::model
