// The RouteFinder / RL4CO .npz formats (docs/PROTOCOLS.md §3.2):
//  * instance files data/<variant>/{val,test}/<N>.npz: locs [I, N+1, 2], demand_linehaul [I, N]
//    (already divided by the capacity), vehicle_capacity [I, 1]; and only where the variant has
//    them demand_backhaul + backhaul_class (B/MB), open_route (O), time_windows + service_time
//    (TW), distance_limit (L);
//  * solution files <N>_sol_pyvrp.npz: actions [I, L] (each route led by 0, right-padded with 0)
//    and costs [I] stored negated.
#pragma once

#include <string>

#include "problem/instance_set.h"
#include "problem/solutions.h"
#include "io/npy.h"

namespace nco {

/// Reads instances; the variant of each instance follows from the keys present (and its
/// open_route / backhaul_class / distance_limit values). Throws DataError naming file and key.
InstanceSet read_rl4co_instances(const io::NpzFile& file, Protocol protocol);

/// An .npz image in that layout (numpy's np.load reads it). Keys are written for every
/// constraint that any instance of the set has; instances without it get neutral values.
std::string write_rl4co_instances(const InstanceSet& set);

SolutionSet read_rl4co_solutions(const io::NpzFile& file);

/// A solution .npz in that layout: actions [I, L] int64 (each route led by 0, right-padded with
/// 0) and costs [I] float32, stored negated as RL4CO's rewards are.
std::string write_rl4co_solutions(const SolutionSet& set);

}  // namespace nco
