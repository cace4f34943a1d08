#include "models/kernels/masked_softmax.h"

#include "models/kernels/cpu_isa.h"

#if defined(CPU_CAPABILITY_AVX2)
#include <ATen/cpu/vec/functional.h>
#include <ATen/cpu/vec/vec.h>

#include <cmath>
#include <cstring>
#endif

namespace nco::model::kernels {

#if defined(CPU_CAPABILITY_AVX2)

bool masked_softmax_supported() { return active_isa() != Isa::Portable; }

namespace {

using Vec = at::vec::Vectorized<float>;

// The last-dimension softmax of ATen's kernel: max, exp(x - max), sum, times the reciprocal of the sum.
void softmax_row(float* row, int64_t width) {
  const float max = at::vec::reduce_all<float>([](Vec& x, Vec& y) { return at::vec::maximum(x, y); }, row, width);
  at::vec::map([max](Vec x) { return (x - Vec(max)).exp(); }, row, row, width);
  const float inverse = 1 / at::vec::reduce_all<float>([](Vec x, Vec y) { return x + y; }, row, width);
  at::vec::map([inverse](Vec x) { return x * Vec(inverse); }, row, row, width);
}

// vec::map2_reduce_all(x * y, x + y) as a compiler that fuses the product into the running sum
// (GCC's default -ffp-contract=fast with FMA) builds it: the first vector a plain product, every
// later one (the partial last one too, in its lanes) a fused multiply-add into the sum.
float dot_contracted(const float* a, const float* b, int64_t size) {
  if (size < Vec::size()) {
    return at::vec::vec_reduce_all<float>([](Vec x, Vec y) { return x + y; }, Vec::loadu(a, size) * Vec::loadu(b, size), size);
  }
  int64_t d = Vec::size();
  Vec acc = Vec::loadu(a) * Vec::loadu(b);
  for (; d < size - (size % Vec::size()); d += Vec::size()) acc = at::vec::fmadd(Vec::loadu(a + d), Vec::loadu(b + d), acc);
  if (size - d > 0) {
    acc = Vec::set(acc, at::vec::fmadd(Vec::loadu(a + d, size - d), Vec::loadu(b + d, size - d), acc), size - d);
  }
  return at::vec::vec_reduce_all<float>([](Vec x, Vec y) { return x + y; }, acc);
}

// One pointer row from its raw scores, in place: t = tanh(x / scale) (copied to `tanh_row` where
// given), then softmax(clip * t + mask row), each step rounded as torch's separate operation.
void pointer_row(float* row, float* tanh_row, const float* mask_row, int64_t width, float scale, float clip) {
  at::vec::map([scale](Vec x) { return (x / Vec(scale)).tanh(); }, row, row, width);
  if (tanh_row != nullptr) std::memcpy(tanh_row, row, static_cast<std::size_t>(width) * sizeof(float));
  at::vec::map2([clip](Vec t, Vec m) { return Vec(clip) * t + m; }, row, row, mask_row, width);
  softmax_row(row, width);
}

}  // namespace

void masked_softmax(float* scores, const float* mask, int64_t batch, int64_t heads, int64_t rows, int64_t width, float scale) {
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t h = 0; h < heads; ++h) {
      for (int64_t p = 0; p < rows; ++p) {
        float* row = scores + ((b * heads + h) * rows + p) * width;
        const float* mask_row = mask + (b * rows + p) * width;
        // div_ then add_: two roundings, as the two separate tensor operations make them.
        at::vec::map2([scale](Vec x, Vec m) { return x / Vec(scale) + m; }, row, row, mask_row, width);
        softmax_row(row, width);
      }
    }
  }
}

void pointer_softmax_saving(float* scores, float* tanh_out, const float* mask, const float* bias, int64_t instances,
                            int64_t rows, int64_t width, float scale, float clip) {
  for (int64_t i = 0; i < instances; ++i) {
    for (int64_t p = 0; p < rows; ++p) {
      const int64_t offset = (i * rows + p) * width;
      float* row = scores + offset;
      if (bias != nullptr) at::vec::map2([](Vec x, Vec b) { return x + b; }, row, row, bias + i * width, width);
      pointer_row(row, tanh_out != nullptr ? tanh_out + offset : nullptr, mask + offset, width, scale, clip);
    }
  }
}

void mixture_pointer_softmax_saving(const float* per_expert, const float* gates, int64_t experts, float* probs,
                                    float* tanh_out, const float* mask, int64_t rows, int64_t width, float scale,
                                    float clip) {
  for (int64_t r = 0; r < rows; ++r) {
    const int64_t offset = r * width;
    float* row = probs + offset;
    const float* g = gates + r * experts;
    const float* x = per_expert + r * experts * width;
    // The gated sum from zero, the experts with a zero gate left out: their products are +-0,
    // which change no sum, so with at most two nonzero gates this is fl(a + b) in whatever order
    // torch's reduction adds the experts (the caller holds it to top k <= 2).
    std::memset(row, 0, static_cast<std::size_t>(width) * sizeof(float));
    for (int64_t e = 0; e < experts; ++e) {
      const float gate = g[e];
      if (gate == 0.0f) continue;
      at::vec::map2([gate](Vec acc, Vec v) { return acc + v * Vec(gate); }, row, row, x + e * width, width);
    }
    pointer_row(row, tanh_out != nullptr ? tanh_out + offset : nullptr, mask + offset, width, scale, clip);
  }
}

void pointer_softmax_backward(const float* tanh, const uint8_t* allowed, const float* additive, const float* grad,
                              float* grad_scores, float* scratch, int64_t rows, int64_t width, float scale, float clip,
                              bool contracted_sum) {
  for (int64_t p = 0; p < rows; ++p) {
    const int64_t offset = p * width;
    const float* t = tanh + offset;
    // The forward's logits: clip * t, then -inf where masked (masked_fill_) or + the additive mask.
    if (allowed != nullptr) {
      const uint8_t* a = allowed + offset;
      for (int64_t j = 0; j < width; ++j) scratch[j] = a[j] != 0 ? clip * t[j] : -INFINITY;
    } else {
      at::vec::map2([clip](Vec x, Vec m) { return Vec(clip) * x + m; }, scratch, t, additive + offset, width);
    }
    softmax_row(scratch, width);
    // torch's last-dimension softmax backward: sum of g p, then (g - sum) * p.
    const float* g = grad + offset;
    const float sum = contracted_sum ? dot_contracted(g, scratch, width)
                                     : at::vec::map2_reduce_all<float>([](Vec x, Vec y) { return x * y; },
                                                                       [](Vec x, Vec y) { return x + y; }, g, scratch, width);
    float* out = grad_scores + offset;
    at::vec::map2([sum](Vec x, Vec y) { return (x - Vec(sum)) * y; }, out, g, scratch, width);
    // grad_logits * clip * (1 - t * t) / scale, left to right as torch evaluates it.
    at::vec::map2([clip, scale](Vec x, Vec tv) { return ((x * Vec(clip)) * (Vec(1.0f) - tv * tv)) / Vec(scale); }, out, out,
                  t, width);
  }
}

#else

bool masked_softmax_supported() { return false; }

void masked_softmax(float*, const float*, int64_t, int64_t, int64_t, int64_t, float) {}

void pointer_softmax_saving(float*, float*, const float*, const float*, int64_t, int64_t, int64_t, float, float) {}

void mixture_pointer_softmax_saving(const float*, const float*, int64_t, float*, float*, const float*, int64_t, int64_t, float,
                                    float) {}

void pointer_softmax_backward(const float*, const uint8_t*, const float*, const float*, float*, float*, int64_t, int64_t, float,
                              float, bool) {}

#endif

}  // namespace nco::model::kernels
