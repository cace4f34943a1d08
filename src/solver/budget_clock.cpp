#include "solver/budget_clock.h"

#include <time.h>

#include <chrono>

namespace nco::solver {

const NamedRegistry<BudgetClockEntry>& budget_clock_registry() {
  static const NamedRegistry<BudgetClockEntry> clocks = [] {
    NamedRegistry<BudgetClockEntry> r("time-limit clock", "the clocks are registered in budget_clock.cpp");
    r.add({BudgetClock::Wall, "wall", "elapsed real time"});
    r.add({BudgetClock::Cpu, "cpu", "CPU time of the thread solving the instance (the same search on a busy machine)"});
    return r;
  }();
  return clocks;
}

std::vector<std::string> budget_clock_names() { return budget_clock_registry().names(); }

BudgetClock parse_budget_clock(const std::string& name) { return budget_clock_registry().at(name).clock; }

const char* budget_clock_name(BudgetClock clock) {
  for (const auto& entry : budget_clock_registry().entries()) {
    if (entry.clock == clock) return entry.name.c_str();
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
