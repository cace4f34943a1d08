// VRP variants as constraint flags, and the two protocols (MVMoE's 16 variants, RouteFinder's 24).
// A variant is parsed from its name, never enumerated by hand: "CVRP", "OVRPBLTW" (MVMoE
// spelling), "OCVRPBLTW" (the paper's) and "ovrpbltw" (RouteFinder's folders) name the same flags.
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "problem/protocol.h"

namespace nco {

/// Capacity C is always on; the other constraints are flags.
struct Variant {
  bool open = false;       ///< O: no return leg (cost and checks)
  bool backhaul = false;   ///< B: pickups (MVMoE: mixed freely; RouteFinder: after all deliveries of a route)
  bool mixed = false;      ///< MB (RouteFinder only): pickups and deliveries interleaved; implies backhaul
  bool limit = false;      ///< L: route duration (length) limit
  bool tw = false;         ///< TW: time windows and service times

  /// MVMoE/RouteFinder code name: CVRP, OVRP, VRPB, ..., OVRPBLTW, VRPMB, ..., OVRPMBLTW.
  std::string name() const;
  /// The paper's name, with the explicit C: CVRP, OCVRP, CVRPB, ..., OCVRPMBLTW.
  std::string paper_name() const;

  /// Parses any of the spellings above (case-insensitive). Throws ConfigError naming the input
  /// and the nearest valid name.
  static Variant parse(std::string_view name);

  bool operator==(const Variant& o) const {
    return open == o.open && backhaul == o.backhaul && mixed == o.mixed && limit == o.limit && tw == o.tw;
  }
  bool operator!=(const Variant& o) const { return !(*this == o); }
};

/// Prints the code name (for test diagnostics and logs).
std::ostream& operator<<(std::ostream& os, const Variant& v);

/// The variants of a protocol in their official order (MVMoE §0 table order; RouteFinder: the
/// same 16, then the 8 MB variants).
const std::vector<Variant>& protocol_variants(Protocol p);

/// The six MVMoE training variants: CVRP, OVRP, VRPB, VRPL, VRPTW, OVRPTW.
const std::vector<Variant>& mvmoe_training_variants();

/// Throws ConfigError if `v` does not exist in protocol `p` (MB under mvmoe).
void require_variant_in(const Variant& v, Protocol p);

}  // namespace nco
