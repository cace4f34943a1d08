// The solver's time-limit clocks: the CPU clock counts only the solving thread's work, so a
// budget means the same search on a busy machine; the wall clock counts real time.
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "core/error.h"
#include "solver/budget_clock.h"

using nco::solver::BudgetClock;
using nco::solver::Stopwatch;

namespace {
/// Keeps the thread busy for about `seconds` of wall time.
double spin_for(double seconds) {
  const auto begin = std::chrono::steady_clock::now();
  volatile double sink = 0.0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count() < seconds) sink = sink + 1.0;
  return sink;
}
}  // namespace

TEST_CASE("budget clock: the CPU stopwatch does not count a sleeping thread, the wall stopwatch does", "[solver]") {
  Stopwatch cpu(BudgetClock::Cpu), wall(BudgetClock::Wall);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  CHECK(wall.exact_seconds() >= 0.3);
  // A sleeping thread uses (almost) no CPU: far below the 0.3 s slept, whatever else the machine runs.
  CHECK(cpu.exact_seconds() < 0.1);
}

TEST_CASE("budget clock: the CPU stopwatch counts the thread's work and samples it every kCpuReadEvery calls", "[solver]") {
  Stopwatch cpu(BudgetClock::Cpu);
  const double first = cpu.seconds();  // call 0 reads the clock
  spin_for(0.05);
  // Calls 1 .. kCpuReadEvery - 1 return the last reading unchanged.
  for (int k = 1; k < Stopwatch::kCpuReadEvery; ++k) CHECK(cpu.seconds() == first);
  const double read = cpu.seconds();  // call kCpuReadEvery reads it again
  CHECK(read > first);
  CHECK(read <= cpu.exact_seconds());
}

TEST_CASE("budget clock: names come from the registry and a bad one is refused by name", "[solver]") {
  CHECK(nco::solver::parse_budget_clock("cpu") == BudgetClock::Cpu);
  CHECK(nco::solver::parse_budget_clock("wall") == BudgetClock::Wall);
  CHECK(std::string(nco::solver::budget_clock_name(BudgetClock::Cpu)) == "cpu");
  try {
    nco::solver::parse_budget_clock("gpu");
    FAIL("accepted an unknown clock");
  } catch (const nco::ConfigError& e) {
    const std::string what = e.what();
    CHECK(what.find("'gpu'") != std::string::npos);
    CHECK(what.find("wall, cpu") != std::string::npos);
  }
}
