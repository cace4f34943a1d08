#include "solver/budget_clock.h"

#include <time.h>

#include <chrono>

#include "core/error.h"
#include "core/strings.h"

namespace nco::solver {

const std::vector<BudgetClockEntry>& budget_clock_registry() {
  static const std::vector<BudgetClockEntry> clocks = {
      {BudgetClock::Wall, "wall", "elapsed real time"},
      {BudgetClock::Cpu, "cpu", "CPU time of the thread solving the instance (the same search on a busy machine)"},
  };
  return clocks;
}

std::vector<std::string> budget_clock_names() {
  std::vector<std::string> names;
  for (const auto& entry : budget_clock_registry()) names.emplace_back(entry.name);
  return names;
}

BudgetClock parse_budget_clock(const std::string& name) {
  for (const auto& entry : budget_clock_registry()) {
    if (name == entry.name) return entry.clock;
  }
  throw ConfigError("unknown time-limit clock '" + name + "' (one of: " + join(budget_clock_names(), ", ") + ")");
}

const char* budget_clock_name(BudgetClock clock) {
  for (const auto& entry : budget_clock_registry()) {
    if (entry.clock == clock) return entry.name;
  }
  return "?";
}

Stopwatch::Stopwatch(BudgetClock clock) : clock_(clock), begin_(0.0) { begin_ = now(); }

double Stopwatch::now() const {
  if (clock_ == BudgetClock::Cpu) {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double Stopwatch::seconds() {
  if (clock_ == BudgetClock::Cpu && calls_++ % kCpuReadEvery != 0) return last_;
  last_ = now() - begin_;
  return last_;
}

}  // namespace nco::solver
