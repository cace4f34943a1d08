// The classical solver's entry point and its methods:
//  * SISR, Slack Induction by String Removals (Christiaens & Vanden Berghe, Transportation Science
//    2020), a ruin-and-recreate search under simulated annealing. Each iteration removes a few
//    strings of consecutive customers from routes close to a random seed customer, then re-inserts
//    the removed customers greedily, each at its cheapest position the judge (route_rules.h)
//    allows, skipping positions at random ("blinks"). It needs nothing from a variant but a route
//    feasibility test, which is why it serves all 40 variants unchanged.
//  * HGS, Vidal's hybrid genetic search (hgs.h), where HgsData::applies (all but MVMoE's backhauls
//    and a few instance shapes it names). `--method auto` runs it wherever it applies: measured
//    against SISR on RouteFinder's published sets (outside the benchmark's instances, 5 CPU s) it
//    is ahead or level on every variant (on CVRP SISR stalls about 0.1-0.2 % above the best
//    known), and SISR serves the rest.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "solver/budget_clock.h"
#include "solver/method.h"
#include "solver/problem.h"
#include "solver/solution.h"

namespace nco::solver {

struct SearchOptions {
  Method method = Method::Auto;
  /// Iterations: SISR's ruin-and-recreate steps, or HGS's offspring (each a full local search).
  int64_t iterations = 0;      ///< stop after this many (0: only the time limit stops it)
  double time_limit = 0.0;     ///< seconds (0: only the iterations stop it)
  BudgetClock clock = BudgetClock::Wall;  ///< what time_limit counts
  uint64_t seed = 1;
  double mean_removed = 10.0;  ///< c-bar: customers removed per iteration on average
  int max_string = 10;         ///< L-max: the longest removed string
  double split_rate = 0.5;     ///< probability of a split string (keeps a middle part in place)
  double split_keep = 0.5;     ///< probability of keeping one more customer of a split string
  double blink_rate = 0.01;    ///< probability of skipping an insertion position
  /// Annealing temperatures as fractions of the instance's mean pairwise distance; the
  /// temperature falls geometrically from start to end over the budget.
  double start_temperature = 0.2;
  double end_temperature = 0.002;
  /// HGS: offspring in a row without a new best since the last restart before the population
  /// starts again from fresh random giant tours, the best found so far kept (Vidal's 20,000).
  int restart_after = 20000;
};

struct SearchResult {
  Solution best;
  Method method = Method::Sisr;   ///< the method that ran (never Auto)
  int64_t iterations = 0;
  int64_t restarts = 0;           ///< HGS: times the population started again (SearchOptions::restart_after)
  double seconds = 0.0;
  bool stopped_by_time = false;   ///< the time limit, not the iteration budget, ended the search
};

/// Searches from `initial` (must be feasible; the result is never worse) or, if null, from a
/// greedy construction (SISR) or random giant tours (HGS). Deterministic for a seed and an
/// iteration budget without time limit. Throws DataError if a customer cannot be served at all,
/// ConfigError if neither budget is set, `initial` is infeasible or the method does not apply.
SearchResult search(const Problem& problem, const SearchOptions& options, const Solution* initial = nullptr);

}  // namespace nco::solver
