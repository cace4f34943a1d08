// The MVMoE / ReLD-MTL pickle formats (docs/PROTOCOLS.md §2.3):
//  * instance files data/<V>/<v><N>_uniform.pkl: a list of per-instance tuples whose layout
//    depends on the variant (A: depot, nodes, demand, capacity; B adds route_limit; C adds
//    service, tw_start, tw_end; D adds both), demands unnormalised and signed (pickups < 0);
//  * solution files: a list of (numpy float64 cost, [customers with 0 between routes]).
#pragma once

#include <string>
#include <string_view>

#include "problem/instance_set.h"
#include "problem/solutions.h"

namespace nco {

/// Parses an instance pickle of variant `variant`. Throws DataError naming `source` and the record.
InstanceSet read_mvmoe_instances(std::string_view bytes, const std::string& source, const Variant& variant);

/// A pickle in the official layout (Python's pickle reads it). All instances must share one
/// variant and the mvmoe protocol. Throws Error otherwise.
std::string write_mvmoe_instances(const InstanceSet& set);

SolutionSet read_mvmoe_solutions(std::string_view bytes, const std::string& source);

/// A solution pickle in the official layout: [(cost, [customers with 0 between routes]), ...]
/// (plain floats for the costs, which the official loaders read as well as numpy float64).
std::string write_mvmoe_solutions(const SolutionSet& set);

}  // namespace nco
