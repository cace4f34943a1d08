// Batched float32 matrix products without ATen's per-matrix overhead. ATen's bmm on CPU loops
// over the batch, and for each matrix selects three views through the dispatcher before it calls
// BLAS; for the decoder's glimpse (one 50x16 by 16x51 product per instance and head, thousands
// per step) that bookkeeping costs about as much as the arithmetic. These call the BLAS routine
// ATen calls from a plain loop over raw pointers.
#pragma once

#include <ATen/core/Tensor.h>

namespace nco::model {

/// a (n, r, k) @ b (n, k, c) -> (n, r, c), bitwise torch::bmm(a, b): the same BLAS routine with
/// the arguments ATen passes it for contiguous operands. Falls back to torch::bmm where that
/// path does not apply (not float32 or not contiguous, autograd recording, products small
/// enough that ATen computes them without BLAS, no BLAS sgemm found).
at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b);

/// The same product where each operand may also be the transpose (of its last two dimensions)
/// of a contiguous tensor, handed to BLAS as a transposed operand instead of being copied. For
/// gradients: not guaranteed to give torch's bits (BLAS kernels differ by transposition).
at::Tensor batched_matmul_any(const at::Tensor& a, const at::Tensor& b);

}  // namespace nco::model
