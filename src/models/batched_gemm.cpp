#include "models/batched_gemm.h"

#include <ATen/record_function.h>
#include <dlfcn.h>
#include <torch/types.h>
#include <torch/utils.h>
#include <torch/autograd.h>
#include <c10/core/InferenceMode.h>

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

namespace {

// bmm's backward as autograd computes it (BmmBackward0: grad @ b^T, a^T @ grad), each product
// through BLAS directly.
class TrackedProduct : public torch::autograd::Function<TrackedProduct> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& a, const at::Tensor& b) {
    ctx->save_for_backward({a, b});
    const at::AutoGradMode untracked(false);
    return product(a, b, false);
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &a = saved[0], &b = saved[1];
    const auto& grad = grads[0];
    return {ctx->needs_input_grad(0) ? product(grad, b.transpose(1, 2), true) : at::Tensor(),
            ctx->needs_input_grad(1) ? product(a.transpose(1, 2), grad, true) : at::Tensor()};
  }
};

bool applies(const at::Tensor& a, const at::Tensor& b) {
  return blas_sgemm() != nullptr && a.dim() == 3 && b.dim() == 3 && a.scalar_type() == at::kFloat &&
         b.scalar_type() == at::kFloat && a.is_contiguous() && b.is_contiguous() && a.size(0) == b.size(0) &&
         a.size(2) == b.size(1) && product_goes_to_blas(a.size(1), a.size(2), b.size(2)) &&
         product_goes_to_blas(a.size(1), b.size(2), a.size(2)) && product_goes_to_blas(a.size(2), a.size(1), b.size(2));
}

// The forward and both gradients against torch::bmm's, on the decoder's shapes (MVMoE's mixture
// pointer: P rows of d = 128 against four experts' keys of N + 1 nodes; d = 64 for CPU sizes).
bool tracked_product_matches_torch() {
  // The probe differentiates: it may run first inside an evaluation's inference mode or no-grad scope.
  const c10::InferenceMode not_inference(false);
  const at::AutoGradMode grad_mode(true);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(97531);
  for (const int64_t n : {20, 50, 100}) {
    for (const int64_t d : {64, 128}) {
      const auto a = torch::randn({3, n, d}, gen).requires_grad_(true);
      const auto b = torch::randn({3, d, 4 * (n + 1)}, gen).requires_grad_(true);
      const auto grad = torch::randn({3, n, 4 * (n + 1)}, gen);
      const auto expected = torch::bmm(a, b);
      const auto got = TrackedProduct::apply(a, b);
      if (!torch::equal(got, expected)) return false;
      const auto ge = torch::autograd::grad({expected}, {a, b}, {grad});
      const auto gg = torch::autograd::grad({got}, {a, b}, {grad});
      if (!torch::equal(ge[0], gg[0]) || !torch::equal(ge[1], gg[1])) return false;
    }
  }
  return true;
}

}  // namespace

at::Tensor tracked_batched_matmul(const at::Tensor& a, const at::Tensor& b) {
  const bool recording = at::GradMode::is_enabled() && (a.requires_grad() || b.requires_grad());
  if (!recording || !applies(a, b)) return batched_matmul(a, b);
  static const bool matches = tracked_product_matches_torch();
  return matches ? TrackedProduct::apply(a, b) : torch::bmm(a, b);
}

}  // namespace nco::model
