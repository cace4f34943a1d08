// The decoder's glimpse: one query per trajectory attends over the nodes of its instance,
//   softmax(q k^T / sqrt(d) + mask) v, heads concatenated,
// to the same bits as multi_head_attention, but cheaper per decoding step:
//   * the keys (transposed) and values are laid out contiguously once per rollout
//     (GlimpseKeys), where the plain path copies them at every step;
//   * the products go to BLAS directly (batched_gemm.h), without bmm's per-matrix dispatch;
//   * the scale, the mask and the softmax are one pass per row of the scores, while it is in
//     cache (kernels/masked_softmax.h), instead of three passes over the (B, H, P, N+1) tensor;
//   * under autograd the attention weights are kept for the backward pass only while the
//     training step's budget lasts (saved_activations.h): the plain path records them at every
//     step, most of a training rollout's memory (about 20 MB per step at N = 100, batch 64);
//     beyond the budget a hand-written backward recomputes them from the same operations.
#pragma once

#include <ATen/core/Tensor.h>

#include "models/arithmetic.h"

namespace nco::model {

/// Keys (B, H, d, M) and values (B, H, M, d), contiguous, of one batch's nodes; and, where
/// prepared, the fused glimpse backward's layouts of them (train.fast_attention, fast_decoder.h:
/// GlimpseBackwardOperands): the keys node by node (B, H, M, d), untracked, and the values
/// transposed (B, H, d, M), through which the values' gradient then flows.
struct GlimpseKeys {
  at::Tensor keys_t, values;
  at::Tensor backward_keys, backward_values_t;
};
/// From the per-head keys and values (B, H, M, d) of reshape_by_heads (any strides).
/// `fused_backward`: also lay out the fused backward's operands, once for every decoding step
/// that reads them (where this CPU runs that backward; ignored elsewhere).
GlimpseKeys prepare_glimpse_keys(const at::Tensor& k, const at::Tensor& v, bool fused_backward = false);

/// The mask of one step's glimpse or pointer over the nodes: its 0 / -inf (or CaDA's 0 / 1 bias)
/// float form, built once per step for both, and, for a 0 / -inf mask, the boolean it came from:
/// what autograd keeps for the backward pass, a quarter of the float's memory at every step.
struct NodeMask {
  at::Tensor additive;  ///< (B, P, M) float, added to the scores
  at::Tensor allowed;   ///< (B, P, M) bool, true where a node may be chosen; undefined for a bias
  /// A bool tensor is an `allowed` mask, a float one an additive mask as it is.
  static NodeMask of(const at::Tensor& mask);
  const at::Tensor& kept() const { return allowed.defined() ? allowed : additive; }
};

// With the step's mask built once (NodeMask) and the arithmetic chosen: Official is what the
// tensor-mask overloads below promise bit for bit; Fast is fast_decoder.h where it applies
// (without autograd; under autograd the glimpse's fused forward and backward, and the pointer's
// only with fast_under_autograd, train.fast_pointer).

at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const NodeMask& mask,
                   DecoderArithmetic arithmetic = DecoderArithmetic::Official);
at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const NodeMask& mask, double clip,
                         const at::Tensor& node_bias = {}, DecoderArithmetic arithmetic = DecoderArithmetic::Official,
                         bool fast_under_autograd = false);

/// q (B, H, P, d); `mask` (B, P, M): bool, true where a node may be attended (0 / -inf), or a
/// float mask added to the scores as it is (CaDA's 0 / 1 bias). Returns (B, P, H*d), bitwise
/// what multi_head_attention(q, k, v, additive mask) gives. Under autograd a bool mask is what
/// is kept for the backward pass (a quarter of the float one, at every decoding step).
at::Tensor glimpse(const at::Tensor& q, const GlimpseKeys& keys, const at::Tensor& mask);

/// The pointer: softmax(clip * tanh(state . keys / sqrt(d)) + mask) over the nodes, state
/// (B, P, d), keys (B, d, M), mask (B, P, M) bool (allowed) or additive float: bitwise the
/// plain expression. Under autograd it keeps its inputs and, while the step's budget lasts
/// (saved_activations.h), its (B, P, M) tanh; its backward recomputes the probabilities (and,
/// beyond the budget, the tanh) instead of the graph recording them at every step. A `node_bias`
/// (B, 1, M) is added to state . keys before the scale: what a head combine's bias becomes when
/// the combine is folded into the keys (factored decoding, decoder.h).
at::Tensor pointer_probs(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip,
                         const at::Tensor& node_bias = {});
/// The pointer's raw scores state . keys / sqrt(d) (B, P, M), before the clipping and the mask.
at::Tensor pointer_scores(const at::Tensor& state, const at::Tensor& keys);

/// Whether the scores become weights in one pass per row (kernels/masked_softmax.h): where that
/// kernel is built and reproduces this process's torch softmax bit for bit (checked once).
bool glimpse_uses_fused_softmax();

/// Whether glimpse() without autograd (and under autograd, where the training step keeps no
/// weights) multiplies one head and block of query rows at a time (blocked_decoder.h): where its
/// bits proved equal to the unblocked path's.
bool glimpse_uses_blocked_forward();
/// Whether pointer_probs() without autograd makes its probabilities in one pass per row
/// (blocked_decoder.h): where its bits proved equal to the plain expression's.
bool pointer_uses_fused_forward();

/// Whether the pointer under autograd takes its one-pass forward (node bias, kept tanh) and
/// backward (blocked_decoder.h): where a probe showed they give the plain bits.
bool pointer_uses_fused_training();
/// Which sum of the softmax backward matched torch's on that probe (kernels/masked_softmax.h).
bool pointer_softmax_sum_contracted();

}  // namespace nco::model
