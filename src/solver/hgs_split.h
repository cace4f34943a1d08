// Prins's Split: the best cutting of a giant tour into routes (Bellman over the tour's positions),
// here with the soft capacities and length limit of HGS: a route's excess is paid for at `penalty`
// per unit, and routes beyond 1.5 capacities are never formed (Vidal's bound, which keeps Split
// linear in practice). Under B a route serves its slice's deliveries first, then its pickups,
// each in the giant tour's order, so every route Split forms keeps the B order; with mixed
// backhauls a route keeps the tour's order and its load peak is priced like the load. The fleet is
// unlimited in both protocols.
#pragma once

#include "solver/hgs_individual.h"

namespace nco::solver {

/// Sets `individual.routes` from `individual.giant` and evaluates it at `penalty`.
void split(const HgsData& data, HgsIndividual& individual, Penalty penalty);

}  // namespace nco::solver
