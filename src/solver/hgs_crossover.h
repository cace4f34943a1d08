// The crossovers of the hybrid genetic search (hgs.h). Ordered crossover (OX) on giant tours, which
// HGS-CVRP uses (Split then cuts the child into routes), and the selective route exchange (SREX,
// Nagata & Kobayashi 2010), which hands whole routes of one parent to the other, so that a child can
// inherit a good set of routes (and their count) rather than an order of customers: the crossover
// PyVRP's HGS uses, chosen here where routes have time windows.
#pragma once

#include <vector>

#include "solver/hgs_individual.h"
#include "solver/random.h"

namespace nco::solver {

/// OX: a random circular slice of `first` in place, the other customers in `second`'s order from
/// the slice's end on.
void ordered_crossover(const std::vector<int>& first, const std::vector<int>& second, std::vector<int>& child, Random& random);

/// Puts each of `missing`, in turn, where it adds the least to the routes' penalised cost: the
/// distance and, at `penalty`, the excess of load and length, the time warp and the load peak (the
/// repair PyVRP gives its SREX offspring), keeping the B order (a delivery no later than a route's
/// first pickup, a pickup no earlier than its last delivery), or on a new route of its own where
/// that is cheaper. Ties go to the first candidate: the new route, then routes and positions in
/// order.
void insert_cheapest(const HgsData& data, std::vector<std::vector<int>>& routes, const std::vector<int>& missing,
                     Penalty penalty);

/// SREX: with both parents' routes in order of their polar angle around the depot, a random run
/// of k consecutive routes of `first` (k at random, 1 to the smaller route count) and the run of k
/// consecutive routes of `second` that shares the most customers with it. Two children: `second`'s
/// run whole with `first`'s other routes less those customers, and `first`'s other routes whole with
/// `second`'s run less theirs; in both, the customers left out (in `first`'s run, not in `second`'s)
/// go, one at a time, to their cheapest places where the B order holds, priced at `penalty` (the
/// distance, and the excess of load and length, time warp and load peak). `child` gets the one
/// cheaper at `penalty`, evaluated.
void selective_route_exchange(const HgsData& data, const HgsIndividual& first, const HgsIndividual& second,
                              HgsIndividual& child, Random& random, Penalty penalty);

}  // namespace nco::solver
