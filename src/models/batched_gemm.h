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

/// a (n, r, k) @ b (n, k, c) under autograd too: forward and backward the bits of torch::bmm and
/// of its backward (grad @ b^T and a^T @ grad, the transposes handed to BLAS as ATen hands them),
/// through BLAS directly. A probe compares both with torch's once per process; where they differ,
/// or the operands are not contiguous float32, it is torch::bmm.
at::Tensor tracked_batched_matmul(const at::Tensor& a, const at::Tensor& b);

/// How B lies in memory for row_major_sgemm: rows of B (inner x cols), or rows of B's transpose.
enum class OperandB { Rows, TransposedRows };

/// One row-major product C (rows x cols) = A (rows x inner) B (inner x cols) whose rows lie
/// `lda`, `ldb`, `ldc` floats apart, through the BLAS routine batched_matmul_any calls and with
/// the arguments it passes for those layouts but those row strides (which change no bit): for
/// kernels that multiply blocks of a tensor in place. False, and nothing done, where no BLAS
/// sgemm was found or a size does not fit BLAS's int.
bool row_major_sgemm(int64_t rows, int64_t inner, int64_t cols, const float* a, int64_t lda, const float* b, int64_t ldb,
                     float* c, int64_t ldc, OperandB b_layout = OperandB::Rows);

/// Whether batched_matmul hands a (rows x inner) @ (inner x cols) product to BLAS at all (ATen
/// multiplies tiny ones with its own loops and treats vectors specially, and so does it).
bool product_goes_to_blas(int64_t rows, int64_t inner, int64_t cols);

}  // namespace nco::model
