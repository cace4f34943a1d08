// Step rules of the RouteFinder protocol (docs/PROTOCOLS.md §3.3): separate delivery and
// pickup counters, linehaul-before-backhaul precedence (B) or the relaxed mixed rule (MB), strict
// time-window comparisons, no epsilon, and the depot override (from a customer the depot is
// always allowed; at the depot only when no customer is). Flags switch the rules per instance.
#include <torch/types.h>

#include "core/error.h"
#include "envs/env_state.h"

namespace nco {

namespace {

using torch::Tensor;

class RouteFinderRules final : public ProtocolRules {
 public:
  void choose_starts(EnvState& s) const override {
    const int64_t n = s.instance.size();
    if (!s.options.multi_start) {
      s.P = s.options.pomo_size > 0 ? s.options.pomo_size : 1;
      return;
    }
    // Every customer is a start, whatever the variant (RL4CO's "all" start selection).
    const int64_t p = s.options.pomo_size > 0 ? s.options.pomo_size : n;
    if (p > n) throw ConfigError("pomo_size " + std::to_string(p) + " exceeds the " + std::to_string(n) + " customers");
    s.start_nodes = torch::arange(1, p + 1, torch::kLong).unsqueeze(0).expand({s.B, p}).contiguous();
    s.P = p;
  }

  void reset(EnvState& s) override {
    prepare(s);
    used_linehaul_ = torch::zeros({s.B, s.P});
    used_backhaul_ = torch::zeros({s.B, s.P});
    // The tour starts at the depot; recording it makes the cost include the first leg.
    record_action(s, s.current);
    update_masks(s);
  }

  void step(EnvState& s, const Tensor& action) override {
    const auto at_depot = action == 0;
    const auto step_length = s.pair_distance(s.current, action);
    const auto ends = torch::max(s.time + step_length, EnvState::at_node(s.instance.tw_start, action)) +
                      EnvState::at_node(s.instance.service, action);
    s.time = torch::where(at_depot, torch::zeros_like(s.time), ends);
    s.length = torch::where(at_depot, torch::zeros_like(s.length), s.length + step_length);
    used_linehaul_ = torch::where(at_depot, torch::zeros_like(used_linehaul_),
                                  used_linehaul_ + EnvState::at_node(s.instance.linehaul, action));
    used_backhaul_ = torch::where(at_depot, torch::zeros_like(used_backhaul_),
                                  used_backhaul_ + EnvState::at_node(s.instance.backhaul, action));
    s.current = action;
    s.visited.scatter_(2, action.unsqueeze(2), true);
    // Done once every node, the depot included, has been visited: tours end back at the depot.
    s.finished = rows_all_true(s.visited);
    record_action(s, action);
    update_masks(s);
  }

  std::unique_ptr<ProtocolRules> gathered(const Tensor& index) const override {
    auto copy = std::make_unique<RouteFinderRules>(*this);  // the per-batch tensors are shared: never written in place
    copy->used_linehaul_ = EnvState::trajectories(used_linehaul_, index);
    copy->used_backhaul_ = EnvState::trajectories(used_backhaul_, index);
    return copy;
  }

  std::vector<MaskTerm> explain(const EnvState& s) const override {
    std::vector<MaskTerm> out;
    mask(s, s.current, used_linehaul_, used_backhaul_, s.length, s.time, s.row_distances(), s.visited, &out);
    return out;
  }

  Tensor context(const EnvState& s, ContextLayout layout) const override {
    if (layout == ContextLayout::RouteFinder || layout == ContextLayout::RouteFinderBaseline) {
      // Available load counts the pickups once there are any on board.
      const auto used = torch::where(used_backhaul_ != 0, used_backhaul_, used_linehaul_);
      auto remaining = s.instance.route_limit.unsqueeze(1) - s.length;
      remaining = remaining.masked_fill(torch::isinf(remaining), routefinder::kUnboundedRemaining);
      if (layout == ContextLayout::RouteFinder) return torch::stack({1.0 - used, s.time, remaining}, 2);
      const auto open = s.instance.open.to(torch::kFloat32).unsqueeze(1).expand({s.B, s.P});
      return torch::stack({1.0 - used, s.time, open, remaining}, 2);
    }
    if (layout == ContextLayout::Cada) {
      const auto open = s.instance.open.to(torch::kFloat32).unsqueeze(1).expand({s.B, s.P});
      return torch::stack({1.0 - used_linehaul_, 1.0 - used_backhaul_, s.time, s.length, open}, 2);
    }
    throw Error("the routefinder protocol provides the routefinder, routefinder-baseline and cada context layouts, "
                "not the mvmoe one");
  }

  void append_counters(std::vector<std::pair<std::string, Tensor>>& out) const override {
    out.emplace_back("used_linehaul", used_linehaul_);
    out.emplace_back("used_backhaul", used_backhaul_);
  }

  std::vector<MaskTerm> unservable(const EnvState& s) const override {
    // A fresh vehicle at the depot is the easiest state for every customer (precedence only
    // restricts deliveries after a pickup).
    const auto zero = torch::zeros({s.B, 1});
    const auto current = torch::zeros({s.B, 1}, torch::kLong);
    const auto visited = torch::zeros({s.B, 1, s.N1}, torch::kBool);
    std::vector<MaskTerm> out;
    mask(s, current, zero, zero, zero, zero, s.depot_dist, visited, &out);
    return out;
  }

 private:
  void prepare(const EnvState& s) {
    const auto& inst = s.instance;
    delivery_row_ = inst.linehaul.unsqueeze(1);
    pickup_row_ = inst.backhaul.unsqueeze(1);
    is_delivery_ = delivery_row_ > 0;
    is_pickup_ = pickup_row_ > 0;
    mixed_ = inst.mixed.view({s.B, 1, 1});
    tw_start_row_ = inst.tw_start.unsqueeze(1);
    tw_end_row_ = inst.tw_end.unsqueeze(1);
    service_row_ = inst.service.unsqueeze(1);
    depot_end_ = inst.tw_end.slice(1, 0, 1).unsqueeze(1);
    limit_ = inst.route_limit.view({s.B, 1, 1});
    closed_return_ = s.depot_dist * s.closed;
    any_backhaul_ = inst.has_backhaul.any().item<bool>();
    any_limit_ = inst.has_limit.any().item<bool>();
    any_tw_ = inst.has_tw.any().item<bool>();
  }

  // The RouteFinder action mask for an arbitrary state, before the depot override. With
  // `explain`, also the terms that attribute every blocked node to its rules.
  Tensor mask(const EnvState& s, const Tensor& current, const Tensor& used_lh, const Tensor& used_bh,
              const Tensor& length, const Tensor& time, const Tensor& from_current, const Tensor& visited,
              std::vector<MaskTerm>* explain) const {
    std::vector<MaskTerm> terms;
    auto add = [&](const char* rule, const Tensor& blocked, const Tensor& excess) {
      if (explain) terms.push_back({rule, blocked, excess});
    };
    // Constraints no instance of the batch has hold neutral values (window [0, inf], limit inf,
    // no pickups) under which their tests always pass, so they are skipped.
    Tensor allowed = ~visited;
    add("visited", visited, Tensor());
    const auto delivery_over = (delivery_row_ + used_lh.unsqueeze(2)) > 1.0;
    if (any_backhaul_) {
      const auto pickup_over = (pickup_row_ + used_bh.unsqueeze(2)) > 1.0;
      // B (class 1): no delivery right after a pickup; a delivery needs some delivery left.
      const auto carrying_pickup = EnvState::at_node(s.instance.backhaul, current).unsqueeze(2) > 0;
      const auto deliveries_left = (is_delivery_ & ~visited).any(2, true);
      const auto class1_ok =
          (is_delivery_ & ~delivery_over & ~carrying_pickup & deliveries_left) | (is_pickup_ & ~pickup_over);
      // MB (class 2): the relaxed check of the official env (a delivery must fit beside the pickups on board).
      const auto mixed_over = delivery_row_ > (1.0 - used_bh.unsqueeze(2));
      const auto class2_ok = ~delivery_over & ~pickup_over & ~mixed_over;
      allowed &= torch::where(mixed_, class2_ok, class1_ok);
      add("capacity", delivery_over & (is_delivery_ | mixed_), delivery_row_ + used_lh.unsqueeze(2) - 1.0);
      add("backhaul_capacity", pickup_over & (is_pickup_ | mixed_), pickup_row_ + used_bh.unsqueeze(2) - 1.0);
      add("precedence", ~mixed_ & is_delivery_ & carrying_pickup, Tensor());
      add("mixed_capacity", mixed_ & mixed_over, delivery_row_ - (1.0 - used_bh.unsqueeze(2)));
    } else {
      allowed &= is_delivery_ & ~delivery_over;
      add("capacity", delivery_over, delivery_row_ + used_lh.unsqueeze(2) - 1.0);
    }
    if (any_limit_) {
      const auto needed = length.unsqueeze(2) + from_current + closed_return_;
      const auto over_limit = needed > limit_;
      allowed &= ~over_limit;
      add("duration_limit", over_limit, needed - limit_);
    }
    if (any_tw_) {
      const auto arrival = time.unsqueeze(2) + from_current;
      const auto reach_ok = arrival < tw_end_row_;
      const auto back = (torch::max(arrival, tw_start_row_) + service_row_ + s.depot_dist) * s.closed;
      const auto return_ok = back < depot_end_;
      allowed &= reach_ok & return_ok;
      add("time_window", ~reach_ok, arrival - tw_end_row_);
      add("tw_return", ~return_ok, back - depot_end_);
    }
    if (!explain) return allowed;

    // The depot's own entry of these terms is meaningless: the override decides it.
    for (auto& t : terms) {
      t.blocked = t.blocked.clone();
      t.blocked.select(2, 0).fill_(false);
    }
    auto depot_blocked = torch::zeros_like(allowed);
    depot_blocked.select(2, 0).copy_((current == 0) & allowed.slice(2, 1).any(2));
    terms.push_back({"depot", depot_blocked, Tensor()});
    *explain = std::move(terms);
    return allowed;
  }

  void update_masks(EnvState& s) const {
    auto allowed = mask(s, s.current, used_linehaul_, used_backhaul_, s.length, s.time, s.row_distances(), s.visited, nullptr);
    // Depot override: always allowed from a customer, at the depot only when no customer is.
    allowed.select(2, 0).copy_(~((s.current == 0) & allowed.slice(2, 1).any(2)));
    s.feasible = allowed;
    // FGE attention: unvisited customers, and the depot always (it is a future candidate).
    s.unvisited = ~s.visited;
    s.unvisited.select(2, 0).fill_(true);
  }

  Tensor used_linehaul_, used_backhaul_;
  Tensor delivery_row_, pickup_row_, is_delivery_, is_pickup_, mixed_;
  Tensor tw_start_row_, tw_end_row_, service_row_, depot_end_, limit_, closed_return_;
  bool any_backhaul_ = false, any_limit_ = false, any_tw_ = false;
};

}  // namespace

std::unique_ptr<ProtocolRules> make_routefinder_rules() { return std::make_unique<RouteFinderRules>(); }

}  // namespace nco
