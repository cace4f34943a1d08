// torch::bmm's float32 product, to the bit, without its per-matrix overhead. ATen's bmm on CPU
// loops over the batch, and for each matrix selects three views through the dispatcher before
// it calls BLAS; for the decoder's glimpse (one 50x16 by 16x51 product per instance and head,
// thousands per step) that bookkeeping costs about as much as the arithmetic. This calls the same
// BLAS routine with the same arguments ATen passes it (so the same kernel, the same bits), from a
// plain loop over raw pointers.
#pragma once

#include <ATen/core/Tensor.h>

namespace nco::model {

/// a (n, r, k) @ b (n, k, c) -> (n, r, c), bitwise torch::bmm(a, b). Falls back to torch::bmm
/// where the fast path does not apply (not float32 or not contiguous, autograd recording,
/// products small enough that ATen computes them without BLAS, no BLAS sgemm found).
at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b);

}  // namespace nco::model
