#include "models/kernels/masked_softmax.h"

#include "models/kernels/cpu_isa.h"

#if defined(CPU_CAPABILITY_AVX2)
#include <ATen/cpu/vec/functional.h>
#include <ATen/cpu/vec/vec.h>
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

void pointer_softmax(float* scores, const float* mask, int64_t rows, int64_t width, float scale, float clip) {
  for (int64_t p = 0; p < rows; ++p) {
    float* row = scores + p * width;
    // Four tensor operations, four roundings: / scale, tanh, * clip, + mask.
    at::vec::map2([scale, clip](Vec x, Vec m) { return Vec(clip) * (x / Vec(scale)).tanh() + m; }, row, row,
                  mask + p * width, width);
    softmax_row(row, width);
  }
}

#else

bool masked_softmax_supported() { return false; }

void masked_softmax(float*, const float*, int64_t, int64_t, int64_t, int64_t, float) {}

void pointer_softmax(float*, const float*, int64_t, int64_t, float, float) {}

#endif

}  // namespace nco::model::kernels
