// The time-window summary of a sequence of visits, so that the time warp of a route assembled
// from pieces of other routes is known in O(1) per piece (Vidal, Crainic, Gendreau & Prins 2013,
// "A hybrid genetic algorithm with adaptive diversity management for a large class of vehicle
// routing problems with time-windows", Computers & Operations Research 40).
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
// B.latest warps. The join is associative, so summaries of prefixes and suffixes compose.
#pragma once

#include <algorithm>

namespace nco::solver {

struct TimeWarpSegment {
  int first = 0, last = 0;  ///< the first and last visit (0: the depot)
  double duration = 0.0, warp = 0.0, earliest = 0.0, latest = 0.0;

  /// One visit: its window [start, end] and its service time.
  [[gnu::always_inline]] static TimeWarpSegment visit(int node, double window_start, double window_end, double service) {
    return {node, node, service, 0.0, window_start, window_end};
  }

  /// A then B, with `travel` from A's last visit to B's first.
  [[gnu::always_inline]] static TimeWarpSegment join(const TimeWarpSegment& a, const TimeWarpSegment& b, double travel) {
    const double reach = a.duration - a.warp + travel;  // from A's start to B's first arrival
    const double wait = std::max(b.earliest - reach - a.latest, 0.0);
    const double late = std::max(a.earliest + reach - b.latest, 0.0);
    return {a.first,
            b.last,
            a.duration + b.duration + travel + wait,
            a.warp + b.warp + late,
            std::max(b.earliest - reach, a.earliest) - wait,
            std::min(b.latest - reach, a.latest) + late};
  }
};

}  // namespace nco::solver
