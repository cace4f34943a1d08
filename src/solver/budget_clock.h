// What a solver's time limit counts: wall-clock seconds, or the CPU seconds of the thread that
// solves the instance. The CPU clock makes a per-instance budget mean the same work on a machine
// shared with other processes (a benchmark run beside a training campaign gets the search it would
// get alone, only later), which is what a quality-at-a-time-limit table must state. One registry of
// names: what --clock accepts, lists in --help and names in its error.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/registry.h"

namespace nco::solver {

enum class BudgetClock {
  Wall,  ///< elapsed real time (steady clock)
  Cpu,   ///< CPU time of the calling thread
};

struct BudgetClockEntry {
  BudgetClock clock;
  std::string name;
  std::string summary;
};

const NamedRegistry<BudgetClockEntry>& budget_clock_registry();
std::vector<std::string> budget_clock_names();
/// Throws ConfigError naming `name` and the valid names (NamedRegistry::at).
BudgetClock parse_budget_clock(const std::string& name);
const char* budget_clock_name(BudgetClock clock);

/// Seconds since construction on the chosen clock. Reading a thread's CPU clock is a system call
/// (about 1 us here, a tenth of a SISR iteration at N = 50), so the CPU stopwatch reads it on every
/// `kCpuReadEvery`-th call and returns the last reading in between: a search overruns its budget
/// by at most that many iterations.
class Stopwatch {
 public:
  static constexpr int kCpuReadEvery = 32;
  explicit Stopwatch(BudgetClock clock);
  /// For the budget checks of a search loop (sampled on the CPU clock).
  double seconds();
  /// Read now, for the reported time.
  double exact_seconds() const { return now() - begin_; }

 private:
  double now() const;
  BudgetClock clock_;
  double begin_;
  double last_ = 0.0;
  int calls_ = 0;
};

}  // namespace nco::solver
