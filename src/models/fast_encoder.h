// The encoders' self-attention in nco's fused glimpse kernel (kernels/fast_attention.h): without a
// mask, softmax(q k^T / 4) v per head of 16 is the glimpse with every node visible, the nodes
// being both the queries and the keys. Under DecoderArithmetic::Fast and without autograd it
// replaces ATen's batched products (one BLAS call per instance and head, each 16 deep) and the
// softmax between them; the result is the same function to float round-off, other bits
// (tests/models/test_fast_attention.cpp). Under autograd it runs so only where asked for
// (train.fast_encoder): through the decoder's recomputing glimpse (glimpse.h) with the fused
// forward and backward kernels, the same gradients to float round-off
// (tests/models/test_fast_training.cpp). Every other case runs the official multi_head_attention.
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

/// The encoders' unmasked self-attention in `arithmetic`: where it is Fast and the kernels apply,
/// fast_multi_head_attention without autograd, and the fused forward and backward under autograd
/// if `fused_under_autograd`; multi_head_attention (the official bits) otherwise.
at::Tensor self_attention(const at::Tensor& q, const at::Tensor& k, const at::Tensor& v, DecoderArithmetic arithmetic,
                          bool fused_under_autograd = false);

/// A module whose self-attention can run in another arithmetic (the encoder layers).
class AttentionArithmetic {
 public:
  virtual ~AttentionArithmetic() = default;
  void set_attention_arithmetic(DecoderArithmetic arithmetic, bool fused_under_autograd) {
    attention_arithmetic_ = arithmetic;
    fused_under_autograd_ = fused_under_autograd;
  }
  DecoderArithmetic attention_arithmetic() const { return attention_arithmetic_; }
  /// Fast also while gradients are recorded (train.fast_encoder).
  bool attention_fused_under_autograd() const { return fused_under_autograd_; }

 private:
  DecoderArithmetic attention_arithmetic_ = DecoderArithmetic::Official;
  bool fused_under_autograd_ = false;
};

/// Sets `arithmetic` (and whether Fast holds under autograd) on every module of `model` (itself
/// included) that is an AttentionArithmetic.
void set_attention_arithmetic(torch::nn::Module& model, DecoderArithmetic arithmetic, bool fused_under_autograd = false);

}  // namespace nco::model
