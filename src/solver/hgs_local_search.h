// The local search of HGS (Vidal 2022): for each customer u, in random order, and each of its
// granular neighbours v, the first improving move among relocating u, (u, x) or (x, u) after v,
// swapping u or (u, x) with v or (v, y), 2-opt within a route and the two 2-opt* between routes
// (x, y: the customers after u, v), also with v the start of v's route and, after the first
// pass, of an empty route; then SWAP* between routes whose polar sectors overlap. With open
// routes, time windows or mixed backhauls also the reversal of a route's first customers up to u
// (a route and its reverse then differ). Moves are priced with the soft capacities, length, time
// warp and mixed backhauls' load peak (HgsData); under B a move that would put a delivery after a
// pickup is not made. The search stops when a whole pass finds nothing.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <vector>

#include "solver/hgs_individual.h"
#include "solver/random.h"

namespace nco::solver {

class HgsLocalSearch {
 public:
  HgsLocalSearch(const HgsData& data, Random& random);

  /// Improves `individual.routes`, pricing moves at `penalty` per unit of excess load, then
  /// evaluates it at `evaluation_penalty` (the population's) and rebuilds its giant tour.
  void run(HgsIndividual& individual, Penalty penalty, Penalty evaluation_penalty);
  /// Repairs an infeasible local-search output as Vidal et al. (Operations Research 2012) do: the
  /// search again at ten times the population's `penalty` and, where that still leaves excess or
  /// time warp, once more at a hundred times. One pass at ten times is not enough where the best
  /// tours sit a little past their windows: on RouteFinder's OVRPTW50 instance 913 (outside the
  /// benchmark's) the search from PyVRP-quality tours at the tenfold price kept 7e-4 of time warp,
  /// cheaper there than the distance it saved, and HGS, with its feasible individuals all from
  /// another basin, ended 2.9 % above PyVRP on three seeds at 5 and at 20 CPU s.
  /// Returns whether the individual came out feasible (it is evaluated at `penalty`).
  bool repair(HgsIndividual& individual, Penalty penalty);

 private:
  /// Delivered and collected amounts (the second is 0 without B).
  struct Load {
    double linehaul = 0.0, backhaul = 0.0;
    Load operator+(const Load& o) const { return {linehaul + o.linehaul, backhaul + o.backhaul}; }
    Load operator-(const Load& o) const { return {linehaul - o.linehaul, backhaul - o.backhaul}; }
  };
  /// A stretch of a route as it was before a move, first..last (empty if last < first), maybe
  /// reversed: the pieces a move builds a new route from, for the B-order test.
  struct Piece {
    int route, first, last;
    bool reversed = false;
  };
  struct Route {
    std::vector<int> nodes;
    std::vector<Load> cumulative;     ///< load of nodes[0..k]
    std::vector<double> distance_to;  ///< cost from the depot to nodes[k]
    Load load;
    double length = 0.0;              ///< what HgsData::leg sums over the route
    int first_pickup = 0;             ///< index of its first pickup (its size if none)
    double penalty = 0.0;             ///< penalty x its excess
    int64_t modified = -1;           ///< move counter when last changed
    int64_t swap_star_tested = -1;
    int sector_start = 0, sector_end = 0;  ///< polar sector of its customers, in 1/65536 turns
    /// Where the order matters (HgsData::sequenced), the summaries (route_segment.h) of the
    /// pieces most moves keep whole: nodes[0..k], nodes[k..], and reversed, nodes[k] down to nodes[0] and the last
    /// down to nodes[k].
    std::vector<RouteSegment> head, tail, reversed_head, reversed_tail;
  };

  double d(int a, int b) const { return data_.leg(a, b); }
  double penalty_of(const Load& load, double length) const {
    return penalty_.load * data_.excess(RouteLoad{load.linehaul, load.backhaul, length});
  }
  // Forced inline: the moves call it in their hottest lines, and GCC's unit-growth limit
  // otherwise leaves it out of line (12 % of a CVRP run, measured).
  [[gnu::always_inline]] int at(int r, int i) const {
    const auto& nodes = routes_[static_cast<std::size_t>(r)].nodes;
    return i < 0 || i >= static_cast<int>(nodes.size()) ? 0 : nodes[static_cast<std::size_t>(i)];
  }
  Load load_to(int r, int i) const { return i < 0 ? Load{} : routes_[static_cast<std::size_t>(r)].cumulative[static_cast<std::size_t>(i)]; }
  /// Cost from customer i of route r to the route's end, the leg home included (0 past the end).
  double tail_cost(int r, int i) const {
    const Route& route = routes_[static_cast<std::size_t>(r)];
    return i >= static_cast<int>(route.nodes.size()) ? 0.0 : route.length - route.distance_to[static_cast<std::size_t>(i)];
  }
  int size_of(int r) const { return static_cast<int>(routes_[static_cast<std::size_t>(r)].nodes.size()); }
  Load q(int c) const { return {data_.demand[static_cast<std::size_t>(c)], data_.pickup[static_cast<std::size_t>(c)]}; }

  void load(const HgsIndividual& individual);
  void refresh(int r);
  /// Where the order matters, fills a route's cached summaries from its nodes.
  void summarise(Route& route) const;
  int empty_route();
  /// Prices a move between two routes: `distance` the change in total, `change_u`, `change_v`
  /// each route's share (for the length limit), and the new loads; false if the distance change
  /// alone cannot pay.
  bool inter_delta(int ru, int rv, double distance, double change_u, double change_v, const Load& new_load_u,
                   const Load& new_load_v, double& delta) const;
  /// Prices a move within route r that changes its length by `distance`.
  double intra_delta(int r, double distance) const;
  /// Under B, whether the route made of `pieces` in order keeps every delivery before every
  /// pickup (each piece of a route that keeps the order; a reversed one must be all of one kind).
  bool ordered(std::initializer_list<Piece> pieces) const;
  /// Under B, whether customer c may go after index `after` of route r (-1: first), the
  /// customer at index `skip` having left it (-2: none).
  bool fits_order(int r, int c, int after, int skip) const;
  /// The summary of a non-empty piece: cached if it starts or ends its route, else joined visit
  /// by visit.
  RouteSegment segment_of(const Piece& piece) const;
  /// The order-dependent penalty of the route made of `pieces` in order: its time warp's and its
  /// load peak's (O(1) per cached piece).
  double sequence_penalty(std::initializer_list<Piece> pieces) const;
  /// sequence_penalty of route r without its customer at index `leaving` (-1: none) and with
  /// customer `arriving` (0: none) after index `after` (SWAP*'s rebuilt routes).
  double rebuilt_penalty(int r, int leaving, int arriving, int after) const;
  /// Where the order matters, adds to a move's `delta` (priced as if its new routes had no time
  /// warp and no peak excess, which bounds it from below) the new routes' sequence_penalty; false
  /// if it then cannot gain.
  bool add_sequence_penalty(double& delta, std::initializer_list<Piece> new_u, std::initializer_list<Piece> new_v) const;
  /// add_sequence_penalty for exchanging u's `length_u` customers with v's `length_v`.
  bool swap_adds_penalty(double& delta, int ru, int iu, int length_u, int rv, int iv, int length_v) const;
  /// The B-order test of exchanging u's `length_u` customers with v's `length_v` (as apply_swap).
  bool swap_keeps_order(int ru, int iu, int length_u, int rv, int iv, int length_v) const;

  // The moves; (ru, iu) is u, (rv, iv) is v, iv = -1 the depot at the start of route rv.
  bool relocate(int ru, int iu, int rv, int iv, int length, bool reversed);
  bool swap_one(int ru, int iu, int rv, int iv);
  bool swap_pair_with_one(int ru, int iu, int rv, int iv);
  bool swap_pairs(int ru, int iu, int rv, int iv);
  bool two_opt(int ru, int iu, int rv, int iv);
  bool reverse_head(int ru, int iu);
  bool two_opt_star_reversing(int ru, int iu, int rv, int iv);
  bool two_opt_star(int ru, int iu, int rv, int iv);
  bool try_pair(int ru, int iu, int rv, int iv, bool u_is_lower);
  bool try_after_depot(int ru, int iu, int rv);
  bool swap_star(int ru, int rv);
  void best_insertions(int from, int into);
  static bool sectors_overlap(const Route& a, const Route& b);

  // Applying a move: save both routes, change them, commit (or undo if the judge refuses).
  bool apply_relocate(int ru, int iu, int length, bool reversed, int rv, int iv);
  bool apply_swap(int ru, int iu, int length_u, int rv, int iv, int length_v);
  void save(int ru, int rv);
  bool commit(int ru, int rv);
  /// Two routes' new customers (ru != rv), committed as one move.
  bool replace_routes(int ru, int rv, std::vector<int> new_u, std::vector<int> new_v);

  const HgsData& data_;
  Random& random_;
  Penalty penalty_;
  std::vector<Route> routes_;
  std::vector<int> saved_u_, saved_v_;
  std::vector<int> route_of_, position_of_;
  std::vector<int64_t> tested_;  ///< per customer: move counter when its pairs were last tried
  std::vector<int> order_;
  std::vector<std::vector<int>> neighbours_;
  /// SWAP*: per customer of one route, the three cheapest insertion positions in the other
  /// (index after which to insert, -1 the depot) and their costs, and its removal gain.
  struct ThreeBest {
    int position[3] = {-2, -2, -2};
    double cost[3] = {0, 0, 0};
    void offer(double c, int p);
  };
  std::vector<ThreeBest> insertion_;
  std::vector<double> removal_;
  int64_t moves_ = 0;
  bool improved_ = false;
};

}  // namespace nco::solver
