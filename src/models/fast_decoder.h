// The decoder's glimpse and pointer in nco's own arithmetic (kernels/fast_attention.h), at the
// tensor level: the shapes and layouts the decoder hands over, one instance at a time. Used only
// where the caller asked for it (eval.fast_attention, and train.fast_attention for the glimpse's
// backward); the official path (glimpse.h) is what every other case runs.
#pragma once

#include <ATen/core/Tensor.h>

#include <string>
#include <utility>
#include <vector>

#include "models/kernels/fast_attention.h"

namespace nco::model {

/// Whether this build and this CPU run fast kernels at the active instruction set (AVX-512 or
/// AVX2 + FMA; NCO_ISA caps it, kernels/cpu_isa.h).
bool fast_attention_available();
/// Whether the active instruction set also has the fused glimpse backward (AVX-512 and AVX2 + FMA both do).
bool fused_backward_available();

/// One line saying which arithmetic the decoder runs when `fast` (eval.fast_attention) is or is
/// not asked for, and at which instruction set (kernels/cpu_isa.h): what nco-eval logs.
std::string describe_decoder_arithmetic(bool fast);

/// The same for a training run (train.fast_attention, train.fast_encoder, train.fast_pointer): what its log says ran.
std::string describe_training_arithmetic(bool fast_attention, bool fast_encoder, bool fast_pointer = false);
/// The active instruction set's name (NCO_ISA, capped by the CPU): "avx512", "avx2", "portable".
std::string active_isa_name();

/// softmax(q k^T / 4 + mask) v, heads of d = 16 concatenated: q (B, H, P, 16) with unit stride
/// in d (any row and head strides), keys_t (B, H, 16, M) and values (B, H, M, 16) contiguous,
/// mask (B, P, M) float contiguous, or a contiguous (P, M) mask expanded over the batch. Returns (B, P, H*16), or an undefined tensor where the kernel
/// does not apply (no kernels at the active instruction set, another d, other types or layouts).
/// `with`: one instruction set's kernels instead of the active ones (tests compare each).
at::Tensor fast_glimpse(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                        const kernels::FastAttentionKernels* with = nullptr);

/// fast_glimpse and its attention weights softmax(q k^T / 4 + mask), (B, H, P, M): what training
/// keeps for fast_glimpse_backward. Their rows are the backward's padded rows (the kernels'
/// glimpse_weights_stride, zero beyond M: it reads them in place), so the tensor is a narrowed view
/// where M is not a whole number of the kernel's tiles. Both undefined where the kernel does not apply.
std::pair<at::Tensor, at::Tensor> fast_glimpse_with_weights(const at::Tensor& q, const at::Tensor& keys_t,
                                                            const at::Tensor& values, const at::Tensor& mask,
                                                            const kernels::FastAttentionKernels* with = nullptr);

/// fast_glimpse_with_weights' weights alone, the same bits, without the values product: what a
/// backward that did not keep them recomputes. Undefined where the kernel does not apply.
at::Tensor fast_glimpse_weights(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                                const kernels::FastAttentionKernels* with = nullptr);

/// The floats per row of the weights fast_glimpse_with_weights keeps at width m (its padded rows).
int64_t fast_glimpse_weights_row(int64_t m);

/// fast_glimpse_backward's operands in the layouts its products read: the keys node by node
/// (B, H, M, 16) and the values transposed (B, H, 16, M), both contiguous. A decoder lays them out
/// once per rollout (prepare_glimpse_keys(..., true)), not the kernel at every decoding step.
struct GlimpseBackwardOperands {
  at::Tensor keys, values_t;
};
/// From keys_t (B, H, 16, M) and values (B, H, M, 16): copies, the values' tracked by autograd
/// (a gradient in values_t's layout flows back to `values`), the keys' not (their gradient is
/// keys_t's).
GlimpseBackwardOperands glimpse_backward_operands(const at::Tensor& keys_t, const at::Tensor& values);

/// The gradients {q, keys_t, values_t} of fast_glimpse's function (the official glimpse's, to
/// float round-off) from the forward's attention weights (B, H, P, M), contiguous or as
/// fast_glimpse_with_weights returns them, and the output's gradient (B, P, H*16); q as for
/// fast_glimpse. The q gradient is (B, H, P, 16) as a transposed view of a contiguous (B, P, H, 16),
/// the layout the heads were cut from (so that autograd's way back to (B, P, H*16) copies nothing);
/// the others (B, H, 16, M) contiguous. Empty where the kernel does not apply (as fast_glimpse).
std::vector<at::Tensor> fast_glimpse_backward(const at::Tensor& q, const GlimpseBackwardOperands& operands,
                                              const at::Tensor& weights, const at::Tensor& grad_out,
                                              const kernels::FastAttentionKernels* with = nullptr);
/// The same from keys_t and values as fast_glimpse takes them, laid out for this call, and the
/// gradients {q, keys_t, values} in those operands' layouts.
std::vector<at::Tensor> fast_glimpse_backward(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values,
                                              const at::Tensor& weights, const at::Tensor& grad_out,
                                              const kernels::FastAttentionKernels* with = nullptr);

/// softmax(clip * tanh((state . keys + node_bias) / sqrt(d)) + mask): state (B, P, d) contiguous
/// with d a multiple of 16, keys (B, d, M) with unit stride along M or the transpose of a
/// contiguous (B, M, d) (copied to the first layout per call), node_bias (B, 1, M) or undefined,
/// mask (B, P, M) float contiguous. Returns (B, P, M), or an undefined tensor where the kernel
/// does not apply.
at::Tensor fast_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias, const at::Tensor& mask,
                        double clip, const kernels::FastAttentionKernels* with = nullptr);

/// fast_pointer's probabilities and, with keep_tanh, the tanh of its scaled scores (B, P, M): what
/// training's fast pointer (train.fast_pointer) keeps for its backward. Undefined where the kernel
/// does not apply (as fast_pointer).
struct FastPointer {
  at::Tensor probs, tanh;
};
FastPointer fast_pointer_saving(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias,
                                const at::Tensor& mask, double clip, bool keep_tanh,
                                const kernels::FastAttentionKernels* with = nullptr);

/// The gradient of fast_pointer's scores state . keys + node_bias (B, P, M) from its probabilities,
/// its tanh and the probabilities' gradient, all (B, P, M) contiguous (kernels::pointer_backward);
/// the state's and keys' gradients are two products of it. Undefined where the kernel does not apply.
at::Tensor fast_pointer_score_gradient(const at::Tensor& probs, const at::Tensor& tanh, const at::Tensor& grad, double clip,
                                       int64_t d, const kernels::FastAttentionKernels* with = nullptr);

}  // namespace nco::model
