// Hybrid genetic search (T. Vidal, "Hybrid genetic search for the CVRP: Open-source implementation
// and SWAP* neighborhood", Computers & Operations Research 140, 2022), written from the paper's
// description: a population of giant tours, ordered crossover, Split into routes, a granular local
// search with SWAP* as the mutation, capacity as a soft constraint at an adaptive penalty,
// survivors chosen by cost and diversity, restarts when it stalls. Beyond the CVRP it serves open
// routes, the length limit (a second penalised excess) and RouteFinder's backhauls (a second
// capacity; deliveries before pickups kept by every move), RouteFinder's mixed backhauls (the load
// peak a third penalised excess) and time windows (time warp, Vidal et al. 2013, at a price of
// its own; routes exchanged whole by the crossover, SREX, there): HgsData::applies says where.
// SISR (search.h) serves every variant, MVMoE's backhauls included.
#pragma once

#include <functional>

#include "solver/problem.h"
#include "solver/search.h"
#include "solver/solution.h"

namespace nco::solver {

/// A feasible solution built without search (SISR's greedy construction), asked for only when
/// the random start has given HGS no feasible individual.
using Construction = std::function<Solution()>;

/// One offspring per iteration. Deterministic for a seed and an iteration budget without time
/// limit. From `initial` (feasible) the result is never worse. Where no initial is given and none
/// of the seeded random giant tours comes out of the local search feasible (tight windows with
/// mixed backhauls, or a budget too short to seed at all), `construct`'s solution joins the
/// population, so the result is never worse than it either. Requires HgsData::applies(problem).
SearchResult hybrid_genetic_search(const Problem& problem, const SearchOptions& options, const Solution* initial,
                                   const Construction& construct);

}  // namespace nco::solver
