// nco-bench kernels: the decoder's fused kernels (models/kernels/fast_attention.h) timed alone,
// one instance at a glimpse's shapes (P query rows over M = P + 1 nodes, heads of 16), at every
// instruction set this build and CPU run, on one thread: the glimpse forward without and with the
// weights training keeps, and the glimpse backward from those weights. What a kernel change is
// measured by before it shows in a training step (where it is a share of many operators).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/json_line.h"

namespace nco::train {

struct KernelBenchShape {
  int64_t rows = 50;    ///< query rows P (POMO trajectories of one instance)
  int64_t width = 51;   ///< nodes M
  int64_t heads = 8;    ///< heads of 16
};

/// One kernel at one instruction set: the fastest of `repeats` rounds of about 0.2 s each.
struct KernelTiming {
  std::string kernel;  ///< glimpse, glimpse_keeping_weights, glimpse_weights_only, glimpse_backward
  std::string isa;
  double seconds_per_call = 0;
  double flops_per_call = 0;  ///< counted multiply-add FLOPs: two products of q k^T's size forward, four backward
};

/// Every kernel at every instruction set this build and CPU run; empty where none does.
std::vector<KernelTiming> time_kernels(const KernelBenchShape& shape, int repeats, uint64_t seed);

/// Its JSON line: microseconds per call, the FLOPs' rate and its fraction of `mm_gflops`.
JsonLine kernel_line(const KernelBenchShape& shape, const KernelTiming& t, double mm_gflops);

}  // namespace nco::train
