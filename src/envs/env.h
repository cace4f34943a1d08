// The batched VRP environment: one state machine over (B instances x P trajectories) for every
// variant of both protocols. Which rules apply is decided per instance by its flags, so a batch
// may mix variants; the step logic exists once per protocol, never per variant.
//
// Protocol of use (POMO):
//   Env env(instance, options);      // precomputes the distance matrix; state at the depot
//   env.step(env.start_nodes());     // the forced first customer of every trajectory
//   while (!env.done()) env.step(policy(env.feasible(), ...));
//   cost = env.cost();               // [B, P] tour lengths
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Tensor.h>

#include "envs/instance.h"

namespace nco {

struct EnvOptions {
  /// Trajectories per instance. 0: the protocol's POMO size (N; for MVMoE backhaul instances
  /// int(0.8 N), the linehaul customers). Without multi_start, 0 means 1.
  int64_t pomo_size = 0;
  /// Whether trajectories get POMO start nodes (start_nodes()). Off for replaying given tours.
  bool multi_start = true;
  /// > 0: every tour segment is rounded as round(len * s) / s (CVRPLib / Solomon cost conventions).
  double cost_rounding_scale = 0.0;
};

/// C_t, the constraint variables a backbone's decoder context reads at each step.
enum class ContextLayout {
  Mvmoe,        ///< [load, current_time, route_length, open] (MTPOMO, MVMoE, ReLD; mvmoe protocol)
  RouteFinder,  ///< [available_load, current_time, remaining_distance (no limit: 10)] (RF-TE)
  Cada,         ///< [Q - used_linehaul, Q - used_backhaul, current_time, route_length, open] (CaDA)
  RouteFinderBaseline,  ///< [available_load, current_time, open, remaining_distance] (RouteFinder's MTPOMO, MVMoE)
};
int64_t context_width(ContextLayout layout);

/// One rule's contribution to the infeasibility of the next node, for diagnostics.
struct MaskTerm {
  std::string rule;     ///< "visited", "capacity", "backhaul_capacity", "duration_limit", "time_window", ...
  at::Tensor blocked;   ///< [B, P, N+1] bool, true where this rule forbids the node
  at::Tensor excess;    ///< [B, P, N+1] f32 amount by which it is violated, or undefined
};

class ProtocolRules;
struct EnvState;

class Env {
 public:
  explicit Env(Instance instance, EnvOptions options = {});
  ~Env();
  Env(Env&&) noexcept;
  Env& operator=(Env&&) noexcept;

  const Instance& instance() const;
  int64_t batch() const;
  int64_t pomo() const;
  int64_t nodes() const;   ///< N + 1
  int64_t steps() const;   ///< step() calls so far (the initial depot counts as one)

  /// Back to the initial state: every trajectory at the depot, nothing visited.
  void reset();

  /// [B, P] int64: the POMO start customer of each trajectory (requires multi_start).
  const at::Tensor& start_nodes() const;

  /// Moves every trajectory to `action` [B, P] int64 (0 = depot). Does not check feasibility:
  /// that is the policy's job (and the checker's); an infeasible move is applied as given.
  void step(const at::Tensor& action);

  /// A new environment on the same instances whose trajectory j of instance b is a copy of this
  /// one's trajectory index[b][j] ([B, P'] int64, any P' >= 1, repeats allowed): what a beam
  /// search branches and prunes with. Both continue independently.
  Env gather_trajectories(const at::Tensor& index) const;

  /// True once every trajectory has served all customers and returned to the depot.
  bool done() const;

  /// [B, P, N+1] bool: true where the node may be chosen next. A finished trajectory may only
  /// choose the depot. What PRE's attention and every final probability use.
  const at::Tensor& feasible() const;
  /// [B, P, N+1] bool: true where the node is not yet visited (depot rules per protocol, depot
  /// always open for finished trajectories). What FGE's attention uses.
  const at::Tensor& unvisited() const;
  const at::Tensor& finished() const;      ///< [B, P] bool
  const at::Tensor& current_node() const;  ///< [B, P] int64

  /// [B, P, m] f32 constraint variables of `layout`. Throws Error if the layout does not exist
  /// in this environment's protocol.
  at::Tensor context(ContextLayout layout) const;

  /// [B, P, T] int64 every node visited so far, starting with the depot.
  at::Tensor actions() const;
  /// [B, P] f32 length of each tour so far (open routes: legs into the depot are free).
  at::Tensor cost() const;
  /// -cost().
  at::Tensor reward() const;

  /// The per-rule infeasibility of the next node in the current state.
  std::vector<MaskTerm> explain() const;

  /// The dynamic state, by name, for diagnostics and the equivalence tests: "current_node"
  /// [B, P] int64, "current_time" and "route_length" [B, P] f32, then the protocol's load
  /// counters ([B, P] f32 in demand fractions: mvmoe "load", what is left on board; routefinder
  /// "used_linehaul", "used_backhaul"). The tensors are the live state: copy them to keep them
  /// past a step.
  std::vector<std::pair<std::string, at::Tensor>> state_variables() const;

 private:
  friend void check_servable(const Instance& instance);
  Env(std::unique_ptr<EnvState> state, std::unique_ptr<ProtocolRules> rules);
  std::unique_ptr<EnvState> state_;
  std::unique_ptr<ProtocolRules> rules_;
};

/// Throws DataError naming the source, the instance and the rule if some customer can never be
/// served (by any route, under this protocol's rules): such an instance would leave a policy with
/// no feasible move.
void check_servable(const Instance& instance);

}  // namespace nco
