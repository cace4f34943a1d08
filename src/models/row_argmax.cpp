#include "models/row_argmax.h"

#include <ATen/ATen.h>

#include <cmath>
#include <vector>

namespace nco::model {

namespace {

// Pass 1 finds the row's largest value with eight running maxima (vectorisable: no index to
// carry), noting any NaN; pass 2 returns the first index holding it.
int64_t argmax_of_row(const float* row, int64_t width) {
  float lanes[8];
  for (float& l : lanes) l = -INFINITY;
  bool nan = false;
  int64_t j = 0;
  for (; j + 8 <= width; j += 8) {
    for (int k = 0; k < 8; ++k) {
      const float v = row[j + k];
      nan |= v != v;
      lanes[k] = v > lanes[k] ? v : lanes[k];
    }
  }
  float best = -INFINITY;
  for (; j < width; ++j) {
    nan |= row[j] != row[j];
    best = row[j] > best ? row[j] : best;
  }
  for (const float l : lanes) best = l > best ? l : best;
  for (int64_t i = 0; i < width; ++i) {
    if (nan ? row[i] != row[i] : row[i] == best) return i;
  }
  return 0;  // a row of -inf only: every value is the largest, the first wins
}

}  // namespace

at::Tensor row_argmax(const at::Tensor& values) {
  if (values.scalar_type() != at::kFloat || !values.is_contiguous() || values.dim() == 0 || values.size(-1) == 0) {
    return values.argmax(-1);
  }
  const int64_t width = values.size(-1), rows = values.numel() / width;
  std::vector<int64_t> shape(values.sizes().begin(), values.sizes().end() - 1);
  auto out = at::empty(shape, values.options().dtype(at::kLong));
  const float* data = values.data_ptr<float>();
  int64_t* index = out.data_ptr<int64_t>();
  for (int64_t r = 0; r < rows; ++r) index[r] = argmax_of_row(data + r * width, width);
  return out;
}

}  // namespace nco::model
