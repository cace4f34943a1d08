#include "models/batched_gemm.h"

#include <dlfcn.h>
#include <torch/torch.h>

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

}  // namespace

at::Tensor batched_matmul(const at::Tensor& a, const at::Tensor& b) {
  const Sgemm sgemm = blas_sgemm();
  const bool recording = at::GradMode::is_enabled() && (a.requires_grad() || b.requires_grad());
  if (!sgemm || recording || a.dim() != 3 || b.dim() != 3 || a.scalar_type() != at::kFloat ||
      b.scalar_type() != at::kFloat || !a.is_contiguous() || !b.is_contiguous() || a.size(0) != b.size(0) ||
      a.size(2) != b.size(1)) {
    return torch::bmm(a, b);
  }
  const int64_t batch = a.size(0), rows = a.size(1), inner = a.size(2), cols = b.size(2);
  // ATen multiplies tiny matrices with its own loops, not BLAS: leave those to it.
  if (inner * rows * cols < 400 || rows == 1 || cols == 1 || !fits_int(rows) || !fits_int(cols) || !fits_int(inner)) {
    return torch::bmm(a, b);
  }
  auto out = at::empty({batch, rows, cols}, a.options());
  // Row-major C = A B is column-major C^T = B^T A^T: the arguments ATen's addmm passes BLAS for
  // contiguous operands ('N', 'N', m = cols, n = rows, k = inner, B first, then A).
  const char no = 'N';
  const int m = static_cast<int>(cols), n = static_cast<int>(rows), k = static_cast<int>(inner);
  const int lda = m, ldb = k, ldc = m;
  const float alpha = 1.0f, beta = 0.0f;
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = out.data_ptr<float>();
  for (int64_t i = 0; i < batch; ++i) {
    sgemm(&no, &no, &m, &n, &k, &alpha, pb + i * inner * cols, &lda, pa + i * rows * inner, &ldb, &beta, pc + i * rows * cols,
          &ldc);
  }
  return out;
}

}  // namespace nco::model
