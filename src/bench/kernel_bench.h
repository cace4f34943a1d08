// nco-bench kernels: the decoder's fused kernels (models/kernels/fast_attention.h) timed alone,
// one instance at a glimpse's shapes (P query rows over M = P + 1 nodes, heads of 16), at every
// instruction set this build and CPU run, on one thread: the glimpse forward without and with the
// weights training keeps, and the glimpse backward from those weights. What a kernel change is
// measured by before it shows in a training step (where it is a share of many operators).
#pragma once

#include <cstdint>
#include <vector>

#include "core/json_line.h"

namespace nco::train {

struct KernelBenchShape {
  int64_t rows = 50;    ///< query rows P (POMO trajectories of one instance)
  int64_t width = 51;   ///< nodes M
  int64_t heads = 8;    ///< heads of 16
};

/// One JSON line per kernel and instruction set: microseconds per call (the fastest of `repeats`
/// rounds of about 0.2 s each), the counted multiply-add FLOPs (two products of q k^T's size
/// forward, four backward), their rate and its fraction of `mm_gflops`. Empty where no
/// instruction set runs the kernels.
std::vector<JsonLine> run_kernel_bench(const KernelBenchShape& shape, int repeats, double mm_gflops, uint64_t seed);

}  // namespace nco::train
