// Step rules of the MVMoE protocol (docs/PROTOCOLS.md §2.4-2.5): one signed load counter (pickups
// have negative demand), backhauls mix freely with deliveries, eps = 1e-5 in every comparison.
// The float32 operations follow the official envs in order, so masks and states are bitwise
// those of the reference implementation; the four flags O, B, L, TW switch the rules per instance.
#include <torch/types.h>

#include "core/error.h"
#include "envs/env_state.h"

namespace nco {

namespace {

using torch::Tensor;

class MvmoeRules final : public ProtocolRules {
 public:
  void choose_starts(EnvState& s) const override {
    const auto& inst = s.instance;
    const int64_t n = inst.size();
    const auto is_linehaul = (inst.linehaul - inst.backhaul).slice(1, 1) > 0;  // [B, N]
    const bool any_backhaul = inst.has_backhaul.any().item<bool>();
    if (!s.options.multi_start) {
      s.P = s.options.pomo_size > 0 ? s.options.pomo_size : 1;
      return;
    }
    int64_t p = s.options.pomo_size > 0 ? s.options.pomo_size : n;
    if (p > n) throw ConfigError("pomo_size " + std::to_string(p) + " exceeds the " + std::to_string(n) + " customers");
    if (any_backhaul) {
      // The official env overwrites the POMO size for backhaul variants: the starts are the first
      // linehaul customers in index order (a backhaul is never feasible right after the depot).
      p = std::min(p, mvmoe::backhaul_pomo_size(n));
      const int64_t fewest = is_linehaul.sum(1).min().item<int64_t>();
      if (fewest < p) {
        throw DataError(inst.source + ": an instance has only " + std::to_string(fewest) + " linehaul customers, fewer than the " +
                        std::to_string(p) + " POMO starts of a backhaul variant");
      }
      const auto index = torch::arange(n, torch::kLong).unsqueeze(0).expand({s.B, n});
      const auto key = torch::where(is_linehaul, index, index + n);
      s.start_nodes = std::get<0>(key.sort(1)).slice(1, 0, p) + 1;
    } else {
      s.start_nodes = torch::arange(1, p + 1, torch::kLong).unsqueeze(0).expand({s.B, p}).contiguous();
    }
    s.P = p;
  }

  void reset(EnvState& s) override {
    prepare(s);
    load_ = torch::ones({s.B, s.P});
    // The official rollout's first move is the forced depot selection.
    step(s, torch::zeros({s.B, s.P}, torch::kLong));
  }

  void step(EnvState& s, const Tensor& action) override {
    const auto at_depot = action == 0;
    load_ = torch::where(at_depot, torch::ones_like(load_), load_ - EnvState::at_node(demand_, action));
    const auto step_length = s.pair_distance(s.current, action);
    s.length = torch::where(at_depot, torch::zeros_like(s.length), s.length + step_length);
    s.current = action;
    s.visited.scatter_(2, action.unsqueeze(2), true);
    s.visited.select(2, 0).copy_(at_depot);  // the depot counts as visited only while standing on it
    if (any_backhaul_) {
      // Back at the depot with no delivery left, the vehicle leaves empty to collect pickups.
      const auto deliveries_left = (is_linehaul_ & ~s.visited).any(2);
      load_ = load_.masked_fill(at_depot & ~deliveries_left & has_backhaul_, 0.0);
    }
    if (any_tw_) {
      const auto ends = torch::max(s.time + step_length, EnvState::at_node(s.instance.tw_start, action)) +
                        EnvState::at_node(s.instance.service, action);
      s.time = torch::where(at_depot | ~has_tw_, torch::zeros_like(s.time), ends);
    }
    s.finished |= rows_all_true(s.visited);
    record_action(s, action);
    update_masks(s);
  }

  std::unique_ptr<ProtocolRules> gathered(const Tensor& index) const override {
    auto copy = std::make_unique<MvmoeRules>(*this);  // the per-batch tensors are shared: never written in place
    copy->load_ = EnvState::trajectories(load_, index);
    return copy;
  }

  std::vector<MaskTerm> explain(const EnvState& s) const override {
    return terms(s, load_, s.length, s.time, s.row_distances(), s.visited, true);
  }

  Tensor context(const EnvState& s, ContextLayout layout) const override {
    if (layout != ContextLayout::Mvmoe) throw Error("the mvmoe protocol provides only the mvmoe context layout");
    const auto open = s.instance.open.to(torch::kFloat32).unsqueeze(1).expand({s.B, s.P});
    return torch::stack({load_, s.time, s.length, open}, 2);
  }

  void append_counters(std::vector<std::pair<std::string, Tensor>>& out) const override { out.emplace_back("load", load_); }

  std::vector<MaskTerm> unservable(const EnvState& s) const override {
    // Probe two depot states: a fresh vehicle (load 1: how deliveries are served) and one that
    // leaves empty after all deliveries are done (load 0: how pickups are served).
    const auto zero = torch::zeros({s.B, 2});
    const auto load = torch::stack({torch::ones({s.B}), torch::zeros({s.B})}, 1);
    auto visited = torch::zeros({s.B, 2, s.N1}, torch::kBool);
    visited.select(2, 0).fill_(true);
    visited.select(1, 1).copy_(is_linehaul_.squeeze(1));
    visited.select(1, 1).select(1, 0).fill_(true);
    const auto from_depot = s.depot_dist.expand({s.B, 2, s.N1});
    auto probe = terms(s, load, zero, zero, from_depot, visited, true);
    const auto pickup_column = (demand_ < 0).unsqueeze(1);  // [B, 1, N+1]
    for (auto& t : probe) {
      t.blocked = torch::where(pickup_column, t.blocked.slice(1, 1, 2), t.blocked.slice(1, 0, 1));
      if (t.excess.defined()) t.excess = torch::where(pickup_column, t.excess.slice(1, 1, 2), t.excess.slice(1, 0, 1));
    }
    return probe;
  }

 private:
  void prepare(const EnvState& s) {
    const auto& inst = s.instance;
    demand_ = inst.linehaul - inst.backhaul;  // the official signed demand
    demand_row_ = demand_.unsqueeze(1);
    is_linehaul_ = demand_row_ > 0;
    has_backhaul_ = inst.has_backhaul.unsqueeze(1);
    has_tw_ = inst.has_tw.unsqueeze(1);
    open_column_ = inst.open.view({s.B, 1});
    any_backhaul_ = inst.has_backhaul.any().item<bool>();
    any_limit_ = inst.has_limit.any().item<bool>();
    any_tw_ = inst.has_tw.any().item<bool>();
    limit_threshold_ = (inst.route_limit + mvmoe::kEps).view({s.B, 1, 1});
    tw_start_row_ = inst.tw_start.unsqueeze(1);
    tw_end_threshold_ = (inst.tw_end + mvmoe::kEps).unsqueeze(1);
    service_row_ = inst.service.unsqueeze(1);
    depot_end_threshold_ = (inst.tw_end.slice(1, 0, 1) + mvmoe::kEps).unsqueeze(1);
    closed_depot_return_ = s.depot_dist * s.closed;
  }

  // The mask rules of the official envs, in their order, for an arbitrary state. Each term is a
  // separate tensor; the masks OR them. `with_excess` adds the violation amounts (diagnostics).
  std::vector<MaskTerm> terms(const EnvState& s, const Tensor& load, const Tensor& length, const Tensor& time,
                              const Tensor& from_current, const Tensor& visited, bool with_excess) const {
    std::vector<MaskTerm> out;
    auto add = [&](const char* rule, Tensor blocked, const Tensor& excess) {
      out.push_back({rule, std::move(blocked), with_excess ? excess : Tensor()});
    };
    add("visited", visited, Tensor());
    const auto load3 = load.unsqueeze(2);
    add("capacity", (load3 + mvmoe::kEps) < demand_row_, with_excess ? demand_row_ - load3 : Tensor());
    if (any_backhaul_) {
      const auto after_pickup = load3 - demand_row_;
      add("backhaul_capacity", after_pickup > 1.0 + mvmoe::kEps, with_excess ? after_pickup - 1.0 : Tensor());
    }
    // Open routes need no return leg, and their depot column is exempt from the L and TW tests.
    const auto exempt_depot = [&](Tensor blocked) {
      blocked.select(2, 0).logical_and_(~open_column_);
      return blocked;
    };
    if (any_limit_) {
      const auto needed = length.unsqueeze(2) + from_current + closed_depot_return_;
      add("duration_limit", exempt_depot(needed > limit_threshold_),
          with_excess ? needed - s.instance.route_limit.view({s.B, 1, 1}) : Tensor());
    }
    if (any_tw_) {
      const auto arrival = torch::max(time.unsqueeze(2) + from_current, tw_start_row_);
      add("time_window", exempt_depot(arrival > tw_end_threshold_),
          with_excess ? arrival - s.instance.tw_end.unsqueeze(1) : Tensor());
      const auto back = arrival + service_row_ + s.depot_dist;
      add("tw_return", (back > depot_end_threshold_) & (s.closed > 0),
          with_excess ? back - s.instance.tw_end.slice(1, 0, 1).unsqueeze(1) : Tensor());
    }
    return out;
  }

  void update_masks(EnvState& s) const {
    // Only the duration and time-window rules read the distances from the current node.
    const auto from_current = any_limit_ || any_tw_ ? s.row_distances() : Tensor();
    const auto all = terms(s, load_, s.length, s.time, from_current, s.visited, false);
    auto blocked = all.front().blocked.clone();
    for (std::size_t i = 1; i < all.size(); ++i) blocked |= all[i].blocked;
    // A finished trajectory may (and must) pick the depot again; it keeps attending to it too.
    blocked.select(2, 0).logical_and_(~s.finished);
    s.feasible = ~blocked;
    s.unvisited = ~s.visited;
    s.unvisited.select(2, 0).logical_or_(s.finished);
  }

  Tensor load_;
  Tensor demand_, demand_row_, is_linehaul_, has_backhaul_, has_tw_, open_column_;
  Tensor limit_threshold_, tw_start_row_, tw_end_threshold_, service_row_, depot_end_threshold_, closed_depot_return_;
  bool any_backhaul_ = false, any_limit_ = false, any_tw_ = false;
};

}  // namespace

std::unique_ptr<ProtocolRules> make_mvmoe_rules() { return std::make_unique<MvmoeRules>(); }

}  // namespace nco
