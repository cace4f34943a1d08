#include "solver/hgs_split.h"

#include <algorithm>
#include <limits>

namespace nco::solver {

void split(const HgsData& data, HgsIndividual& individual, Penalty penalty) {
  const std::vector<int>& giant = individual.giant;
  const int n = static_cast<int>(giant.size());
  // best[j]: cheapest cutting of the first j customers; cut[j]: where its last route starts.
  std::vector<double> best(static_cast<std::size_t>(n) + 1, std::numeric_limits<double>::infinity());
  std::vector<int> cut(static_cast<std::size_t>(n) + 1, 0);
  best[0] = 0.0;
  for (int i = 0; i < n; ++i) {
    // The route of giant[i..j] serves, under B, its deliveries first, then its pickups, each in
    // giant order (without B, or with mixed backhauls, every customer in giant order on the
    // delivering side): `head` runs from the depot through the deliveries, `tail` from the first
    // pickup to the last.
    double linehaul = 0.0, backhaul = 0.0, head = 0.0, tail = 0.0;
    int last_delivery = 0, first_pickup = 0, last_pickup = 0;  // 0: none yet
    // Where the order matters beyond length, the summaries (route_segment.h) of both sides.
    RouteSegment delivering, collecting;
    for (int j = i; j < n; ++j) {
      const int c = giant[static_cast<std::size_t>(j)];
      const bool collects = data.ordered && data.is_pickup(c);
      linehaul += data.demand[static_cast<std::size_t>(c)];
      backhaul += data.pickup[static_cast<std::size_t>(c)];
      if ((linehaul > 1.5 || backhaul > 1.5) && j > i) break;
      if (data.sequenced) {
        RouteSegment& side = collects ? collecting : delivering;
        const int last = collects ? last_pickup : last_delivery;
        side = last == 0 ? data.visit(c) : RouteSegment::join(side, data.visit(c), data.travel(last, c));
      }
      if (collects) {
        if (first_pickup == 0) {
          first_pickup = c;
        } else {
          tail += data.leg(last_pickup, c);
        }
        last_pickup = c;
      } else {
        head += data.leg(last_delivery, c);
        last_delivery = c;
      }
      const double closing = first_pickup == 0 ? data.leg(last_delivery, 0)
                                               : data.leg(last_delivery, first_pickup) + tail + data.leg(last_pickup, 0);
      double excess = HgsData::excess(linehaul) + HgsData::excess(backhaul) + data.length_excess(head + closing);
      double warp = 0.0;
      if (data.sequenced) {  // its pickups follow all of its deliveries
        const RouteSegment route = last_delivery == 0 ? collecting
                                   : first_pickup == 0
                                       ? delivering
                                       : RouteSegment::join(delivering, collecting, data.travel(last_delivery, first_pickup));
        warp = data.has_tw ? data.warp_from_depot(route) : 0.0;
        excess += data.peak_excess(route);
      }
      const double cost = best[static_cast<std::size_t>(i)] + head + closing + penalty.load * excess + penalty.warp * warp;
      if (cost < best[static_cast<std::size_t>(j) + 1]) {
        best[static_cast<std::size_t>(j) + 1] = cost;
        cut[static_cast<std::size_t>(j) + 1] = i;
      }
    }
  }
  individual.routes.clear();
  for (int j = n; j > 0; j = cut[static_cast<std::size_t>(j)]) {
    auto& route = individual.routes.emplace_back(giant.begin() + cut[static_cast<std::size_t>(j)], giant.begin() + j);
    if (data.ordered) std::stable_partition(route.begin(), route.end(), [&](int c) { return !data.is_pickup(c); });
  }
  individual.evaluate(data, penalty);
}

}  // namespace nco::solver
