// Which arithmetic a model's attention runs.
#pragma once

namespace nco::model {

/// The arithmetic of the glimpse and the pointer, and of the encoders' self-attention. Official
/// (the default): the official code's bits, by the fastest path that proved to give them (blocked
/// and fused forwards, recomputing backwards). Fast: nco's own fused kernels (fast_decoder.h,
/// fast_encoder.h: the same function to float round-off, other bits), where this CPU runs them:
/// without autograd the glimpse, the pointer and the encoders' self-attention; under autograd
/// (train.fast_attention) the glimpse's forward and backward (the pointer stays official there
/// unless train.fast_pointer asks for its fused forward and score gradient, and so do the encoders
/// unless train.fast_encoder asks for theirs). Reference: the official operations one
/// after another, every intermediate recorded under autograd: what the blocked, fused and
/// recomputing paths are tested against, and what measures their saving.
enum class DecoderArithmetic { Official, Fast, Reference };

}  // namespace nco::model
