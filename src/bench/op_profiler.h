// Where a workload's time goes, by tensor operator: calls and self time (the time inside the
// operator minus the operators it called) of every aten:: operator, on every thread, through the
// dispatcher's RecordFunction hooks. The hooks slow each operator down by about a microsecond,
// so profile in a separate pass (nco-bench --profile-ops), never while timing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nco::train {

struct OpTime {
  std::string name;
  int64_t calls = 0;
  double self_seconds = 0;
};

class OpProfiler {
 public:
  /// Starts profiling (one profiler may be live at a time).
  OpProfiler();
  ~OpProfiler();
  OpProfiler(const OpProfiler&) = delete;
  OpProfiler& operator=(const OpProfiler&) = delete;

  /// The operators seen so far, largest self time first.
  std::vector<OpTime> table() const;

 private:
  uint64_t handle_ = 0;
};

/// `a` plus `sign` times `b`, operator by operator (sign -1: what a profile gained between two
/// of its tables), largest self time first; operators left with no calls are dropped.
std::vector<OpTime> combine_profiles(const std::vector<OpTime>& a, const std::vector<OpTime>& b, int sign);

}  // namespace nco::train
