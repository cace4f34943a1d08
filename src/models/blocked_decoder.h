// The decoder's glimpse and pointer without autograd, with fewer passes over their scores. The
// plain paths write whole score tensors to memory and read them back: the glimpse's (B, H, P, N+1),
// 32 MB per instance and decoding step at N = 1000, three times, and the pointer's (B, P, N+1)
// through four elementwise operations and a softmax, each a pass of its own. Here the glimpse
// works a block of query rows at a time, so that a block's scores stay in cache from the product
// that makes them to the product that consumes them, and the pointer's elementwise operations
// and softmax are one pass per row.
//
// Each glimpse block's product is the BLAS routine the unblocked path calls on the whole matrix,
// restricted to the block's rows (row_major_sgemm). Whether that gives the same bits is BLAS's
// business: OpenBLAS's Haswell sgemm kernel (the one it runs on this project's Intel and AMD
// machines) gives a row the same bits in a block as in the whole product only where blocks start
// at multiples of its 12-row micro-tile, so blocks are whole multiples of 48 rows (a multiple of
// every micro-tile height of OpenBLAS's x86 sgemm kernels), and glimpse.cpp compares both paths
// on probes before it relies on them. The elementwise work is kernels/masked_softmax.h: torch's
// operations, rounded as torch rounds them.
#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace nco::model {

/// softmax(q k^T / sqrt(d) + mask) v, heads concatenated: q (B, H, P, d) with unit stride in d and
/// its rows any fixed stride apart (as reshape_by_heads leaves them), keys_t (B, H, d, M) and
/// values (B, H, M, d) contiguous, mask (B, P, M) float contiguous, added to the scores. Returns
/// (B, P, H*d), or an undefined tensor where this path does not apply (no BLAS, no vector kernel,
/// layouts or sizes the unblocked path would hand to ATen's own loops rather than to BLAS).
/// `block_floats` bounds one block's scores (rows x M floats); 0 picks the default.
at::Tensor blocked_glimpse(const at::Tensor& q, const at::Tensor& keys_t, const at::Tensor& values, const at::Tensor& mask,
                           int64_t block_floats = 0);

/// softmax(clip * tanh(state keys / sqrt(d)) + mask) over the nodes: state (B, P, d)
/// contiguous, keys (B, d, M) contiguous or the transpose of a contiguous (B, M, d) (the
/// encoder's output as the decoder passes it: which one depends on the encoder's last
/// normalisation), mask (B, P, M) float contiguous. Returns (B, P, M), or an undefined
/// tensor where this path does not apply (as above). The products are the plain path's, whole.
at::Tensor fused_pointer(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& mask, double clip);

/// The pointer's forward in training: the same, with a node bias (B, 1, M) contiguous added to the
/// products before the scale where given (a folded head combine's, decoder.h), and the tanh of the
/// scaled scores (B, P, M) returned too where `keep_tanh` (what the backward needs). The bits of
/// softmax(clip * tanh((state keys + bias) / sqrt(d)) + mask) as torch's separate operations give
/// them; undefined tensors where the path does not apply.
struct FusedPointer {
  at::Tensor probs, tanh;
};
FusedPointer fused_pointer_saving(const at::Tensor& state, const at::Tensor& keys, const at::Tensor& node_bias,
                                  const at::Tensor& mask, double clip, bool keep_tanh);

/// The pointer's backward up to its products: from the kept tanh t (B, P, M), the step's mask
/// (`kept`: bool, true where allowed, or the additive float mask; (B, P, M) contiguous) and the
/// probabilities' gradient, the gradient of the raw scores, softmax's backward and the chain
/// through clip * tanh(. / sqrt(d)), as torch's separate operations give it (one pass per row
/// instead of nine). Undefined where the path does not apply. `contracted_sum`: how torch's softmax
/// backward sums g p in this build (kernels/masked_softmax.h); pointer_softmax_sum_contracted()
/// (glimpse.h) says which one matched.
at::Tensor fused_pointer_score_gradient(const at::Tensor& tanh, const at::Tensor& kept, const at::Tensor& grad, double clip,
                                        int64_t d, bool contracted_sum);

/// The rows per block for P query rows over M nodes: a multiple of 48 rows within `block_floats`
/// (at least 48), or all P rows where they are fewer. The last block holds what is left.
int64_t decoder_block_rows(int64_t rows, int64_t width, int64_t block_floats);

}  // namespace nco::model
