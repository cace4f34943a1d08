#include "solver/hgs.h"

#include <numeric>
#include <string>

#include "core/error.h"
#include "solver/hgs_crossover.h"
#include "solver/hgs_individual.h"
#include "solver/hgs_local_search.h"
#include "solver/hgs_population.h"
#include "solver/hgs_split.h"
#include "solver/random.h"

namespace nco::solver {

namespace {

// The search's answer: the population's best or the initial solution where that is better,
// checked against the env's rules. The population always holds a feasible individual by now (the
// initial solution or the construction), so there is always a best.
Solution answer(const Problem& problem, HgsPopulation& population, const Solution* initial) {
  const RouteRules rules(problem);
  Solution best;
  if (const auto& individual = population.best()) {
    best.routes = individual->routes;
    best.reprice(rules);
  }
  if (initial && (best.routes.empty() || initial->cost < best.cost)) {
    best = *initial;
    best.reprice(rules);
  }
  std::string why;
  if (best.routes.empty() || !tour_feasible(problem, best.tour(problem), &why)) {
    throw Error(problem.label + ": the genetic search produced no feasible solution (" +
                (best.routes.empty() ? std::string("none found") : why) + "); this is a solver bug");
  }
  return best;
}

}  // namespace

SearchResult hybrid_genetic_search(const Problem& problem, const SearchOptions& options, const Solution* initial,
                                   const Construction& construct) {
  if (!HgsData::applies(problem)) {
    throw ConfigError(problem.label + ": the hybrid genetic search does not serve " + problem.variant.name() + " under " +
                      protocol_name(problem.protocol) +
                      "'s rules (MVMoE's backhauls, customers both delivering and collecting under B, or a length "
                      "limit on legs whose cost is not their length); use the SISR method");
  }
  Stopwatch stopwatch(options.clock);
  auto out_of_time = [&] { return options.time_limit > 0 && stopwatch.seconds() >= options.time_limit; };
  HgsParameters parameters;
  if (options.restart_after <= 0) {
    throw ConfigError("the genetic search's restart_after must be positive (" + std::to_string(options.restart_after) + ")");
  }
  parameters.restart_after = options.restart_after;
  const HgsData data(problem, parameters);
  Random random(options.seed);
  HgsLocalSearch local_search(data, random);
  HgsPopulation population(data, random);

  // The local search is the mutation; an infeasible output is, half the time, repaired at a
  // raised penalty (Vidal's rule, HgsLocalSearch::repair).
  auto educate_and_add = [&](HgsIndividual& individual) {
    local_search.run(individual, population.penalty(), population.penalty());
    bool best = population.add(individual, true);
    if (!individual.feasible && random.below(2) == 0 && local_search.repair(individual, population.penalty())) {
      best = population.add(individual, false) || best;
    }
    return best;
  };
  std::vector<int> customers(static_cast<std::size_t>(problem.n));
  std::iota(customers.begin(), customers.end(), 1);
  auto seed_population = [&] {
    for (int k = 0; k < 4 * parameters.min_population && !out_of_time(); ++k) {
      HgsIndividual individual;
      individual.giant = customers;
      random.shuffle(individual.giant);
      split(data, individual, population.penalty());
      educate_and_add(individual);
    }
  };

  // A feasible solution joins as it is, then once more after the local search (unless the time
  // is up: then it is the answer as it is).
  auto add_feasible = [&](const Solution& solution) {
    HgsIndividual start;
    start.routes = solution.routes;
    start.evaluate(data, population.penalty());
    start.giant_from_routes(data);
    population.add(start, false);
    if (!out_of_time()) educate_and_add(start);
  };
  if (initial) add_feasible(*initial);
  seed_population();
  // Vidal's HGS starts from random giant tours alone, and on most instances some come out of the
  // local search feasible. Where none does, the search can spend its whole budget without one:
  // on RouteFinder's VRPMBTW100 (instance 905, 5 CPU s) it did, and the answer was one vehicle
  // per customer. The greedy construction is feasible by design, so it ends that case; where
  // seeding found a feasible individual nothing changes.
  if (!population.best()) add_feasible(construct());

  SearchResult result;
  int64_t idle = 0;
  HgsIndividual child;
  for (int64_t it = 0;; ++it) {
    if (options.iterations > 0 && it >= options.iterations) break;
    if (out_of_time()) {
      result.stopped_by_time = true;
      break;
    }
    if (population.size() == 0) break;  // only if the time ran out while reseeding after a restart
    const HgsIndividual& first = population.tournament();
    const HgsIndividual& second = population.tournament();
    // With time windows, routes are exchanged whole (SREX): measured on RouteFinder's VRPBTW100, a
    // giant-tour crossover leaves HGS a route more than it needs, which it cannot shed.
    if (data.has_tw) {
      selective_route_exchange(data, first, second, child, random, population.penalty());
    } else {
      ordered_crossover(first.giant, second.giant, child.giant, random);
      split(data, child, population.penalty());
    }
    idle = educate_and_add(child) ? 0 : idle + 1;
    result.iterations = it + 1;
    if (it % parameters.penalty_every == 0) population.adapt_penalty();
    if (idle >= parameters.restart_after) {
      population.restart();
      seed_population();
      idle = 0;
      ++result.restarts;
    }
  }

  result.best = answer(problem, population, initial);
  result.seconds = stopwatch.exact_seconds();
  return result;
}

}  // namespace nco::solver
