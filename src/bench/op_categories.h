// The few groups a profile's operators fall into, so that "where does the step go beyond its
// matrix products" reads as six lines instead of a hundred operator names:
//   products      what FlopCounter counts (mm, bmm, addmm.., nco's batched, glimpse and pointer
//                 kernels): the work the machine's mm rate measures
//   softmax_norm  softmax and normalisation layers, forward and backward
//   sampling      drawing and choosing: exponential_ (torch's multinomial), argmax, max, topk
//   memory        operators that move or fill memory: copy_, cat, gather, index, masked_fill_..
//   views         shape bookkeeping without arithmetic (select, slice, as_strided, view..):
//                 cheap per call, dear in numbers
//   autograd      the backward graph's nodes (autograd::engine::evaluate_function: ...), beyond
//                 the operators they call: the engine's work per node, and the own loops of
//                 nco's hand-written backward passes (the recomputing glimpse's softmax backward)
//   elementwise   everything else: pointwise arithmetic and reductions
// The time outside every operator (the autograd engine, nco's own loops) is what a profiled
// pass's wall time leaves after the operators' self times.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "bench/op_profiler.h"

namespace nco::train {

inline constexpr std::array<const char*, 7> kOpCategories = {"products", "softmax_norm", "sampling", "memory", "views",
                                                             "autograd",  "elementwise"};

/// The category of the operator `name` (an entry of kOpCategories).
std::string op_category(const std::string& name);

struct CategoryTime {
  std::string category;
  double self_seconds = 0;
  int64_t calls = 0;
};

/// The profile summed by category, in kOpCategories' order (every category present, zero if
/// none of its operators ran).
std::vector<CategoryTime> by_category(const std::vector<OpTime>& ops);

}  // namespace nco::train
