// The pointer of MVMoE's decoder under factored decoding: the head combine is a mixture of linear
// experts, each folded into the pointer keys (decoder.h), so a step's scores are the gated sum of
// the experts' scores,
//   probs = softmax(clip * tanh(sum_e gates[e] * per_expert[e] / sqrt(d)) + mask),
// per_expert (B, P, E * M) the experts' raw scores side by side (each with its folded bias),
// gates (B, P, E) zero but for each row's top k.
//
// Written as tensor operations that is a product and a sum over a (B, P, E, M) tensor, then four
// elementwise passes and a softmax over (B, P, M), each a pass over memory of its own. Here the
// forward is one pass per row (kernels/masked_softmax.h: the gated sum, tanh, clip, mask and
// softmax while the row is in cache), and the backward runs the nodes autograd would run on the
// tensor operations, without the forward's (B, P, E, M) products kept for them. Both give the
// tensor operations' bits, so training's numbers do not change: with at most two nonzero gates
// per row the gated sum is one rounding whatever the order of the experts, every other step is
// torch's own operation rounded as torch rounds it, and the backward is torch's own nodes. A probe
// checks both directions against the tensor operations once per process before they are used;
// where it fails, or top k > 2, the tensor operations run.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

#include "models/glimpse.h"

namespace nco::model {

/// The probabilities above (B, P, M); `topk` is the mixture's top k (the one-pass path needs <= 2).
/// Under autograd, gradients flow to per_expert and gates.
at::Tensor mixture_pointer_probs(const at::Tensor& per_expert, const at::Tensor& gates, const NodeMask& mask, double clip,
                                 int64_t d, int64_t topk);

/// The same as plain tensor operations (what the one-pass path is checked against).
at::Tensor plain_mixture_pointer_probs(const at::Tensor& per_expert, const at::Tensor& gates, const at::Tensor& additive,
                                       double clip, int64_t d);

/// Whether mixture_pointer_probs takes the one-pass path (top k <= 2 aside): where the kernels are
/// built and the probe found the tensor operations' bits, forward and backward.
bool mixture_pointer_uses_fused();

}  // namespace nco::model
