// The greedy choice of a decoding step: torch.argmax over the last axis, in one pass per row.
// ATen's argmax reduction costs about 1 ms per (1000 x 1001) probability tensor, a decoding step's
// at N = 1000, as much as the rest of the step's bookkeeping; a plain loop costs a fraction. The
// result is torch's exactly: the first index of the largest value, a NaN counting as the largest.
#pragma once

#include <ATen/core/Tensor.h>

namespace nco::model {

/// values (..., M) float: the (...) int64 index of each row's largest value (the first of equal
/// ones; the first NaN where a row has one), as values.argmax(-1). Other types and layouts go to
/// torch's argmax.
at::Tensor row_argmax(const at::Tensor& values);

}  // namespace nco::model
