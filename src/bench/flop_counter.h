// Counts the floating-point operations of the matrix products a piece of code runs, from the
// shapes of the operands of every aten::mm / addmm / bmm / baddbmm / addbmm call and of nco's own
// batched_matmul, blocked glimpse and fused pointer, which call BLAS directly (2 m k n per product; backward products included,
// since autograd dispatches them the same way). Matrix
// products are what a machine's `mm` rate measures, so achieved GFLOP/s over this count is the
// fraction of the limit. Elementwise work (softmax, masks, tanh) is not counted: it is cheap in
// FLOPs and dear in memory traffic, and counting it would flatter the fraction.
//
// It hooks the dispatcher (RecordFunction), which slows every op down: count in a separate
// pass, never while timing.
#pragma once

#include <cstdint>
#include <string>

namespace nco::train {

/// Whether the operator `name` is one whose products FlopCounter counts.
bool counted_as_product(const std::string& name);

class FlopCounter {
 public:
  /// Starts counting on every thread (one counter may be live at a time).
  FlopCounter();
  ~FlopCounter();
  FlopCounter(const FlopCounter&) = delete;
  FlopCounter& operator=(const FlopCounter&) = delete;

  /// FLOPs counted since construction.
  double flops() const;
  /// Matrix-product calls counted since construction.
  int64_t calls() const;

 private:
  uint64_t handle_ = 0;
};

}  // namespace nco::train
