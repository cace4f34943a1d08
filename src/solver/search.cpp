#include "solver/search.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "solver/budget_clock.h"
#include "solver/hgs.h"
#include "solver/hgs_individual.h"
#include "solver/random.h"
#include "solver/route_rules.h"

namespace nco::solver {

namespace {

/// Independent skips with probability p, drawn as geometric gaps between skips: one draw per
/// skip instead of one per trial, with the same distribution.
class Blinks {
 public:
  Blinks(double p, Random& random) : log_keep_(p > 0 ? std::log1p(-p) : 0.0), random_(random) { draw(); }
  bool skip() {
    if (log_keep_ == 0.0) return false;
    if (gap_-- > 0) return false;
    draw();
    return true;
  }

 private:
  void draw() {
    if (log_keep_ == 0.0) return;
    const double g = std::floor(std::log(1.0 - random_.uniform()) / log_keep_);
    gap_ = g > 1e9 ? int64_t{1000000000} : static_cast<int64_t>(g);
  }
  double log_keep_;
  Random& random_;
  int64_t gap_ = 0;
};

class Sisr {
 public:
  Sisr(const Problem& problem, const SearchOptions& options)
      : p_(problem), rules_(problem), options_(options), random_(options.seed), blinks_(options.blink_rate, random_) {
    const int n = p_.n;
    neighbours_.resize(static_cast<std::size_t>(n) + 1);
    for (int c = 1; c <= n; ++c) {
      auto& list = neighbours_[static_cast<std::size_t>(c)];
      for (int o = 1; o <= n; ++o) {
        if (o != c) list.push_back(o);
      }
      std::stable_sort(list.begin(), list.end(), [&](int a, int b) { return p_.d(c, a) < p_.d(c, b); });
    }
    double total = 0.0;
    for (const float v : p_.dist) total += v;
    mean_distance_ = total / static_cast<double>(std::max<std::size_t>(1, p_.dist.size() - static_cast<std::size_t>(n) - 1));
    for (int c = 1; c <= n; ++c) pickups_ |= p_.is_pickup(c);
    capacity_only_ = !pickups_ && !p_.variant.limit && !p_.variant.tw;
    if (p_.variant.tw) margin_ = rules_.lateness_margin();
    route_of_.assign(static_cast<std::size_t>(n) + 1, -1);
  }

  Solution construct() {
    Solution s;
    std::vector<int> all(static_cast<std::size_t>(p_.n));
    std::iota(all.begin(), all.end(), 1);
    recreate(s, all);
    return s;
  }

  SearchResult run(Solution start) {
    Stopwatch stopwatch(options_.clock);
    SearchResult result;
    Solution current = std::move(start);
    result.best = current;
    const double t0 = options_.start_temperature * mean_distance_;
    const double t1 = options_.end_temperature * mean_distance_;
    for (int64_t it = 0;; ++it) {
      const double elapsed = stopwatch.seconds();
      double progress = 0.0;
      if (options_.iterations > 0) {
        if (it >= options_.iterations) break;
        progress = static_cast<double>(it) / static_cast<double>(options_.iterations);
      }
      if (options_.time_limit > 0) {
        if (elapsed >= options_.time_limit) {
          result.stopped_by_time = true;
          break;
        }
        progress = std::max(progress, elapsed / options_.time_limit);
      }
      const double temperature = t0 * std::pow(t1 / t0, progress);
      candidate_ = current;
      const std::vector<int> removed = ruin(candidate_);
      recreate(candidate_, removed);
      if (candidate_.cost < result.best.cost - 1e-12) result.best = candidate_;
      if (candidate_.cost < current.cost - temperature * std::log(random_.uniform() + 1e-300)) std::swap(current, candidate_);
      result.iterations = it + 1;
    }
    result.seconds = stopwatch.exact_seconds();
    std::string why;
    if (!tour_feasible(p_, result.best.tour(p_), &why)) {
      throw Error(p_.label + ": the search produced an infeasible solution (" + why + "); this is a solver bug");
    }
    return result;
  }

 private:
  double price(const std::vector<int>& route) const { return rules_.route_cost(route.data(), static_cast<int>(route.size())); }

  // Removes strings of customers from routes near a random seed customer; returns them.
  std::vector<int> ruin(Solution& s) {
    const int n = p_.n;
    for (std::size_t r = 0; r < s.routes.size(); ++r) {
      for (const int c : s.routes[r]) route_of_[static_cast<std::size_t>(c)] = static_cast<int>(r);
    }
    const double mean_cardinality = static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(1, s.routes.size()));
    const double longest = std::min<double>(options_.max_string, mean_cardinality);
    const double most_strings = 4.0 * options_.mean_removed / (1.0 + longest) - 1.0;
    const int strings = static_cast<int>(random_.uniform() * most_strings) + 1;
    const int seed = 1 + random_.below(n);

    std::vector<char> ruined(s.routes.size(), 0);
    std::vector<int> removed;
    int done = 0;
    auto ruin_route_at = [&](int c) {
      const int r = route_of_[static_cast<std::size_t>(c)];
      if (r < 0 || ruined[static_cast<std::size_t>(r)]) return;
      ruined[static_cast<std::size_t>(r)] = 1;
      ++done;
      auto& route = s.routes[static_cast<std::size_t>(r)];
      const int size = static_cast<int>(route.size());
      const int at = static_cast<int>(std::find(route.begin(), route.end(), c) - route.begin());
      const int cap = std::max(1, std::min(size, static_cast<int>(longest)));
      const int length = 1 + random_.below(cap);
      int kept = 0;
      if (length < size && random_.uniform() < options_.split_rate) {
        kept = 1;
        while (length + kept < size && random_.uniform() < options_.split_keep) ++kept;
      }
      // A window of length + kept consecutive customers containing c; the kept part is a
      // contiguous block inside it that stays in place.
      const int window = length + kept;
      const int lo = std::max(0, at - window + 1), hi = std::min(at, size - window);
      const int first = lo + random_.below(hi - lo + 1);
      const int keep_from = kept > 0 ? first + random_.below(length + 1) : first + window;
      std::vector<int> rest;
      for (int k = 0; k < size; ++k) {
        const bool in_window = k >= first && k < first + window;
        const bool kept_here = k >= keep_from && k < keep_from + kept;
        if (in_window && !kept_here) {
          removed.push_back(route[static_cast<std::size_t>(k)]);
        } else {
          rest.push_back(route[static_cast<std::size_t>(k)]);
        }
      }
      // Taking customers out can break a route: under MVMoE a pickup may only follow enough
      // deliveries and itself makes room for later ones, and float32 sums need not obey the
      // triangle inequality to the last bit. Customers the rules then refuse are removed too.
      for (int bad; (bad = rules_.first_violation(rest.data(), static_cast<int>(rest.size()))) >= 0;) {
        removed.push_back(rest[static_cast<std::size_t>(bad)]);
        rest.erase(rest.begin() + bad);
      }
      route = std::move(rest);
    };
    ruin_route_at(seed);
    for (const int c : neighbours_[static_cast<std::size_t>(seed)]) {
      if (done >= strings) break;
      ruin_route_at(c);
    }
    s.routes.erase(std::remove_if(s.routes.begin(), s.routes.end(), [](const auto& r) { return r.empty(); }), s.routes.end());
    return removed;
  }

  // The order the removed customers go back in: random, largest demand, farthest from or
  // closest to the depot, or (with time windows) earliest deadline first.
  void order(std::vector<int>& customers) {
    const double draw = random_.uniform() * (p_.variant.tw ? 13.0 : 11.0);
    if (draw < 4.0) {
      random_.shuffle(customers);
      return;
    }
    auto by = [&](auto key) {
      std::stable_sort(customers.begin(), customers.end(), [&](int a, int b) { return key(a) > key(b); });
    };
    if (draw < 8.0) {
      by([&](int c) { return p_.linehaul[c] + p_.backhaul[c]; });
    } else if (draw < 10.0) {
      by([&](int c) { return p_.d(0, c); });
    } else if (draw < 11.0) {
      by([&](int c) { return -p_.d(0, c); });
    } else {
      by([&](int c) { return -p_.tw_end[c]; });
    }
  }

  // Greedy insertion with blinks: each customer at its cheapest allowed position, or alone.
  void recreate(Solution& s, std::vector<int> customers) {
    order(customers);
    // Each route's delivered and collected totals, for the cheap capacity test (may_fit).
    totals_.assign(s.routes.size(), {0.0, 0.0});
    for (std::size_t r = 0; r < s.routes.size(); ++r) {
      for (const int o : s.routes[r]) {
        totals_[r].first += p_.linehaul[static_cast<std::size_t>(o)];
        totals_[r].second += p_.backhaul[static_cast<std::size_t>(o)];
      }
    }
    prefixes_.resize(s.routes.size());
    for (auto& prefix : prefixes_) prefix.valid = false;
    const bool insertion_test = rules_.has_insertion_test() && !capacity_only_;
    if (insertion_test) {
      summaries_.resize(s.routes.size());
      for (std::size_t r = 0; r < s.routes.size(); ++r) {
        summaries_[r] = rules_.summarize(s.routes[r].data(), static_cast<int>(s.routes[r].size()));
      }
    }
    for (const int c : customers) {
      double best = std::numeric_limits<double>::infinity();
      int best_route = -1, best_position = 0;
      // A route of its own first (unlimited fleet, so it is always an option).
      if (rules_.route_feasible(&c, 1)) best = price({c});
      for (std::size_t r = 0; r < s.routes.size(); ++r) {
        const auto& route = s.routes[r];
        const int size = static_cast<int>(route.size());
        if (!may_fit(totals_[r], c)) continue;
        const bool fits_anywhere = surely_fits(totals_[r], c);
        const RoutePrefix* prefix = nullptr;
        for (int pos = 0; pos <= size; ++pos) {
          if (blinks_.skip()) continue;
          const int a = pos == 0 ? 0 : route[static_cast<std::size_t>(pos - 1)];
          const int b = pos == size ? 0 : route[static_cast<std::size_t>(pos)];
          const bool free_return = b == 0 && p_.variant.open;
          const double delta =
              static_cast<double>(p_.leg(a, c)) + (free_return ? 0.0 : static_cast<double>(p_.leg(c, b)) - p_.leg(a, b));
          if (delta >= best) continue;
          // Without walking the route where the rules reduce to totals, length and order
          // (RouteRules::surely_allows); the walk below decides everything else.
          auto added_length = [&] {
            if (!p_.variant.limit) return 0.0;
            return static_cast<double>(p_.d(a, c)) + (free_return ? 0.0 : static_cast<double>(p_.d(c, b)) - p_.d(a, b));
          };
          if (fits_anywhere || (insertion_test && rules_.surely_allows(summaries_[r], c, pos, added_length()))) {
            best = delta;
            best_route = static_cast<int>(r);
            best_position = pos;
            continue;
          }
          if (!prefix) prefix = &prefix_for(r, c, s.routes[r]);
          if (!prefix->ok[static_cast<std::size_t>(pos)]) continue;
          VehicleState state = prefix->states[static_cast<std::size_t>(pos)];
          if (!rules_.can_visit(state, c)) continue;
          rules_.visit(state, c);
          // The time windows' necessary test first (no walk): arriving at the next customer after
          // its latest feasible arrival, by more than any float32 round-off, fails for sure.
          if (p_.variant.tw && pos < size &&
              static_cast<double>(state.time) + p_.d(c, route[static_cast<std::size_t>(pos)]) >
                  prefix->latest[static_cast<std::size_t>(pos)] + margin_) {
            continue;
          }
          if (!rules_.continue_feasible(state, route.data() + pos, size - pos)) continue;
          best = delta;
          best_route = static_cast<int>(r);
          best_position = pos;
        }
      }
      if (best == std::numeric_limits<double>::infinity()) {
        // Unreachable after require_servable: a route of its own always works.
        throw Error(p_.label + ": customer " + std::to_string(c) + " fits nowhere");
      }
      const std::pair<double, double> load{p_.linehaul[static_cast<std::size_t>(c)], p_.backhaul[static_cast<std::size_t>(c)]};
      if (best_route < 0) {
        s.routes.push_back({c});
        totals_.push_back(load);
        prefixes_.resize(s.routes.size());
        prefixes_.back().valid = false;
        if (insertion_test) summaries_.push_back(rules_.summarize(&c, 1));
      } else {
        auto& route = s.routes[static_cast<std::size_t>(best_route)];
        route.insert(route.begin() + best_position, c);
        prefixes_[static_cast<std::size_t>(best_route)].valid = false;
        totals_[static_cast<std::size_t>(best_route)].first += load.first;
        totals_[static_cast<std::size_t>(best_route)].second += load.second;
        if (insertion_test) {
          summaries_[static_cast<std::size_t>(best_route)] = rules_.summarize(route.data(), static_cast<int>(route.size()));
        }
      }
    }
    s.reprice(rules_);
  }

  // A necessary condition on the route's totals (cheap): RouteFinder's counters and, without
  // pickups, MVMoE's load can never exceed one vehicle's capacity on one route.
  bool may_fit(const std::pair<double, double>& route_totals, int c) const {
    if (p_.protocol == Protocol::Mvmoe && pickups_) return true;
    return route_totals.first + p_.linehaul[static_cast<std::size_t>(c)] <= 1.0 + 1e-4 &&
           route_totals.second + p_.backhaul[static_cast<std::size_t>(c)] <= 1.0 + 1e-4;
  }

  // Whether the judge would accept `c` anywhere in the route without walking it: with capacity
  // the only constraint and the totals clear of the capacity by far more than float32 round-off
  // (or the 1e-5 tolerance) could ever matter.
  bool surely_fits(const std::pair<double, double>& route_totals, int c) const {
    if (!capacity_only_) return false;
    return route_totals.first + p_.linehaul[static_cast<std::size_t>(c)] <= 1.0 - 1e-4;
  }

  // The vehicle's states before each position of a route (and whether that prefix is allowed),
  // kept per route while one recreate inserts its customers: they depend on the route's customers
  // and, under MVMoE, on whether the vehicle leaves loaded (the route, with the customer to be
  // inserted, holds a delivery), so a route is walked again only after an insertion changed it or
  // for a customer that changes how it leaves.
  struct RoutePrefix {
    bool valid = false;
    bool route_has_delivery = false;
    bool leaves_loaded = false;
    std::vector<VehicleState> states;
    std::vector<char> ok;
    /// With time windows: the latest arrival at each customer (before waiting for its window to
    /// open) from which the rest of the route can still keep every window, in double; -inf where
    /// none can. Loads and the duration limit are not in it: a necessary condition only.
    std::vector<double> latest;
  };

  const RoutePrefix& prefix_for(std::size_t r, int c, const std::vector<int>& route) {
    RoutePrefix& prefix = prefixes_[r];
    if (!prefix.valid) {
      prefix.route_has_delivery = false;
      for (const int o : route) prefix.route_has_delivery |= p_.demand[static_cast<std::size_t>(o)] > 0;
    }
    const bool leaves_loaded = prefix.route_has_delivery || p_.demand[static_cast<std::size_t>(c)] > 0;
    if (prefix.valid && prefix.leaves_loaded == leaves_loaded) return prefix;
    prefix.valid = true;
    prefix.leaves_loaded = leaves_loaded;
    prefix.states.resize(route.size() + 1);
    prefix.ok.assign(route.size() + 1, 0);
    VehicleState state = rules_.at_depot(leaves_loaded);
    prefix.states[0] = state;
    prefix.ok[0] = 1;
    for (std::size_t k = 0; k < route.size(); ++k) {
      if (!rules_.can_visit(state, route[k])) break;
      rules_.visit(state, route[k]);
      prefix.states[k + 1] = state;
      prefix.ok[k + 1] = 1;
    }
    if (p_.variant.tw) rules_.latest_arrivals(route.data(), static_cast<int>(route.size()), prefix.latest);
    return prefix;
  }

  const Problem& p_;
  RouteRules rules_;
  SearchOptions options_;
  Random random_;
  Blinks blinks_;
  Solution candidate_;                     // reused every iteration (keeps its buffers)
  std::vector<RoutePrefix> prefixes_;      // per route of the solution being recreated
  std::vector<std::pair<double, double>> totals_;  // per route: delivered, collected
  std::vector<RouteSummary> summaries_;            // per route, where the rules have an insertion test
  std::vector<std::vector<int>> neighbours_;
  std::vector<int> route_of_;
  double mean_distance_ = 1.0;
  bool pickups_ = false;
  bool capacity_only_ = false;  // no pickups, no duration limit, no time windows
  double margin_ = 0.0;          // RouteRules::lateness_margin(), with time windows
};

}  // namespace

SearchResult search(const Problem& problem, const SearchOptions& options, const Solution* initial) {
  if (options.iterations <= 0 && options.time_limit <= 0) {
    throw ConfigError("the solver needs an iteration budget or a time limit (or both)");
  }
  require_servable(problem);
  Solution start;
  if (initial) {
    std::string why;
    if (!tour_feasible(problem, initial->tour(problem), &why)) {
      throw ConfigError(problem.label + ": the initial solution is infeasible (" + why + ")");
    }
    start = *initial;
    start.reprice(RouteRules(problem));
  }
  const Method method =
      options.method == Method::Auto ? (HgsData::applies(problem) ? Method::Hgs : Method::Sisr) : options.method;
  SearchResult result;
  if (method == Method::Hgs) {
    const Construction construct = [&] { return Sisr(problem, options).construct(); };
    result = hybrid_genetic_search(problem, options, initial ? &start : nullptr, construct);
  } else {
    Sisr sisr(problem, options);
    if (!initial) start = sisr.construct();
    result = sisr.run(std::move(start));
  }
  result.method = method;
  return result;
}

}  // namespace nco::solver
