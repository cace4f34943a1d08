// Prins's Split: the best cutting of a giant tour into routes (Bellman over the tour's positions),
// here with the soft capacity of HGS: a route's excess load is paid for at `penalty` per unit, and
// routes beyond 1.5 capacities are never formed (Vidal's bound, which keeps Split linear in
// practice). The fleet is unlimited in both protocols.
#pragma once

#include "solver/hgs_individual.h"

namespace nco::solver {

/// Sets `individual.routes` from `individual.giant` and evaluates it at `penalty`.
void split(const HgsData& data, HgsIndividual& individual, double penalty);

}  // namespace nco::solver
