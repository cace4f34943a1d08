// The summary of a sequence of visits that a join needs, so that the order-dependent excess of a
// route assembled from pieces of other routes is known in O(1) per piece: its time warp (Vidal,
// Crainic, Gendreau & Prins 2013, "A hybrid genetic algorithm with adaptive diversity management
// for a large class of vehicle routing problems with time-windows", Computers & Operations
// Research 40) and, with mixed backhauls, its load peak.
//
// Time warp is the lateness a route is forgiven: a vehicle arriving after a window's end is
// taken back to that end and the difference counted, so later visits are judged as if it had
// been on time. Of a sequence visited in order, four numbers tell everything a join needs:
//   duration  its travel, service and waiting (the clock runs duration - warp from the start
//             of service at its first visit to the end of service at its last);
//   warp      the time warp inside it;
//   earliest, latest  the start times at its first visit between which the sequence runs with
//             that warp and no more waiting than it must (starting earlier only waits, later
//             only warps).
// Joining A then B with a leg of `travel` between them: B's first visit is reached
// `A.duration - A.warp + travel` after A starts; arriving before B.earliest waits, after
// B.latest warps. Without windows every visit's window is [0, inf) and the warp stays 0.
//
// Mixed backhauls (RouteFinder's MB): a delivery may follow pickups, and its amount must fit in
// the capacity left beside what the vehicle has collected so far (delivered + collected totals
// are each within the capacity too; those do not depend on the order). Two numbers per sequence:
//   collected  its pickups' total;
//   peak       the largest of its deliveries' amount plus what the sequence collected before it
//              (-inf if it has no delivery, so that a join adds nothing for it).
// Joining A then B: B's deliveries come after A's pickups, so peak = max(A.peak, B.peak +
// A.collected). Both joins are associative, so summaries of prefixes and suffixes compose.
#pragma once

#include <algorithm>
#include <limits>

namespace nco::solver {

struct RouteSegment {
  int first = 0, last = 0;  ///< the first and last visit (0: the depot)
  double duration = 0.0, warp = 0.0, earliest = 0.0, latest = 0.0;
  double collected = 0.0, peak = -std::numeric_limits<double>::infinity();

  /// One visit: its window [start, end], its service time, what it collects and what it delivers
  /// (-inf: nothing).
  [[gnu::always_inline]] static RouteSegment visit(int node, double window_start, double window_end, double service,
                                                   double collect, double deliver) {
    return {node, node, service, 0.0, window_start, window_end, collect, deliver};
  }

  /// A then B, with `travel` from A's last visit to B's first.
  [[gnu::always_inline]] static RouteSegment join(const RouteSegment& a, const RouteSegment& b, double travel) {
    const double reach = a.duration - a.warp + travel;  // from A's start to B's first arrival
    const double wait = std::max(b.earliest - reach - a.latest, 0.0);
    const double late = std::max(a.earliest + reach - b.latest, 0.0);
    return {a.first,
            b.last,
            a.duration + b.duration + travel + wait,
            a.warp + b.warp + late,
            std::max(b.earliest - reach, a.earliest) - wait,
            std::min(b.latest - reach, a.latest) + late,
            a.collected + b.collected,
            std::max(a.peak, b.peak + a.collected)};
  }
};

}  // namespace nco::solver
