#include "models/batched_gemm.h"

#include <ATen/record_function.h>
#include <dlfcn.h>
#include <torch/types.h>
#include <torch/utils.h>

#include <limits>

namespace nco::model {

namespace {

// The Fortran BLAS entry point libtorch calls (column-major, arguments by pointer).
using Sgemm = void (*)(const char* transa, const char* transb, const int* m, const int* n, const int* k, const float* alpha,
                       const float* a, const int* lda, const float* b, const int* ldb, const float* beta, float* c,
                       const int* ldc);

Sgemm blas_sgemm() {
  static const Sgemm sgemm = reinterpret_cast<Sgemm>(dlsym(RTLD_DEFAULT, "sgemm_"));
  return sgemm;
}

bool fits_int(int64_t v) { return v <= std::numeric_limits<int>::max(); }

// How an operand lies in memory: row-major contiguous, or the transpose of a row-major
// contiguous matrix (its last two strides swapped), or neither.
enum class Layout { RowMajor, Transposed, Other };

Layout layout_of(const at::Tensor& t) {
  if (t.is_contiguous()) return Layout::RowMajor;
  if (t.dim() == 3 && t.stride(1) == 1 && t.stride(2) == t.size(1) && t.stride(0) == t.size(1) * t.size(2)) {
    return Layout::Transposed;
  }
  return Layout::Other;
}

at::Tensor product(const at::Tensor& a, const at::Tensor& b, bool any_layout) {
  const Sgemm sgemm = blas_sgemm();
  const bool recording = at::GradMode::is_enabled() && (a.requires_grad() || b.requires_grad());
  const Layout la = layout_of(a), lb = layout_of(b);
  const bool layouts_ok = any_layout ? (la != Layout::Other && lb != Layout::Other)
                                     : (la == Layout::RowMajor && lb == Layout::RowMajor);
  if (!sgemm || recording || a.dim() != 3 || b.dim() != 3 || a.scalar_type() != at::kFloat ||
      b.scalar_type() != at::kFloat || !layouts_ok || a.size(0) != b.size(0) || a.size(2) != b.size(1)) {
    return torch::bmm(a, b);
  }
  const int64_t batch = a.size(0), rows = a.size(1), inner = a.size(2), cols = b.size(2);
  if (!product_goes_to_blas(rows, inner, cols)) return torch::bmm(a, b);
  // Seen by the dispatcher's observers as a product of its own (nco-bench's FLOP counter counts it).
  RECORD_FUNCTION("nco::batched_matmul", std::vector<c10::IValue>({a, b}));
  auto out = at::empty({batch, rows, cols}, a.options());
  // Row-major C = A B is column-major C^T = B^T A^T. A row-major operand is, read column-major,
  // its own transpose ('N' with the row length as leading dimension); a transposed one is 'T'.
  // For two row-major operands these are exactly the arguments ATen's addmm passes BLAS.
  const char trans_b = lb == Layout::RowMajor ? 'N' : 'T', trans_a = la == Layout::RowMajor ? 'N' : 'T';
  const int m = static_cast<int>(cols), n = static_cast<int>(rows), k = static_cast<int>(inner);
  const int ldb = lb == Layout::RowMajor ? m : k, lda = la == Layout::RowMajor ? k : n, ldc = m;
  const float alpha = 1.0f, beta = 0.0f;
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = out.data_ptr<float>();
  for (int64_t i = 0; i < batch; ++i) {
    sgemm(&trans_b, &trans_a, &m, &n, &k, &alpha, pb + i * inner * cols, &ldb, pa + i * rows * inner, &lda, &beta,
          pc + i * rows * cols, &ldc);
  }
  return out;
}

}  // namespace

bool product_goes_to_blas(int64_t rows, int64_t inner, int64_t cols) {
  // ATen multiplies tiny matrices with its own loops, not BLAS, and treats vectors specially:
  // those stay with it.
  return inner * rows * cols >= 400 && rows > 1 && cols > 1 && inner > 1 && fits_int(rows * cols) &&
         fits_int(rows * inner) && fits_int(inner * cols);
}

bool row_major_sgemm(int64_t rows, int64_t inner, int64_t cols, const float* a, int64_t lda, const float* b, int64_t ldb,
                     float* c, int64_t ldc, OperandB b_layout) {
  const Sgemm sgemm = blas_sgemm();
  if (!sgemm || !fits_int(rows) || !fits_int(inner) || !fits_int(cols) || !fits_int(lda) || !fits_int(ldb) || !fits_int(ldc)) {
    return false;
  }
  // Column-major C^T = B^T A^T, as in product().
  const char trans_a = 'N', trans_b = b_layout == OperandB::Rows ? 'N' : 'T';
  const int m = static_cast<int>(cols), n = static_cast<int>(rows), k = static_cast<int>(inner);
  const int ld_b = static_cast<int>(ldb), ld_a = static_cast<int>(lda), ld_c = static_cast<int>(ldc);
  const float alpha = 1.0f, beta = 0.0f;
  sgemm(&trans_b, &trans_a, &m, &n, &k, &alpha, b, &ld_b, a, &ld_a, &beta, c, &ld_c);
  return true;
}

at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b) { return product(a, b, false); }

at::Tensor batched_matmul_any(const at::Tensor& a, const at::Tensor& b) { return product(a, b, true); }

}  // namespace nco::model
