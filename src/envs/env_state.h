// Internal: the state shared by Env and the protocol rule sets. Not part of the public API.
#pragma once

#include <vector>

#include <torch/types.h>

#include "envs/env.h"

namespace nco {

/// [..., M] bool -> [...]: whether every entry of each row is true, as t.all(-1), stopping at a
/// row's first false (at N = 1000 the visited rows: ATen reads all 1001 entries of each).
inline torch::Tensor rows_all_true(const torch::Tensor& t) {
  if (t.scalar_type() != torch::kBool || !t.is_contiguous() || t.dim() == 0) return t.all(-1);
  const int64_t width = t.size(-1), rows = width == 0 ? 0 : t.numel() / width;
  auto out = torch::empty(t.sizes().slice(0, t.dim() - 1), t.options());
  const bool* in = t.data_ptr<bool>();
  bool* o = out.data_ptr<bool>();
  for (int64_t r = 0; r < rows; ++r) {
    const bool* row = in + r * width;
    int64_t j = 0;
    while (j < width && row[j]) ++j;
    o[r] = j == width;
  }
  if (width == 0) out.fill_(true);
  return out;
}

struct EnvState {
  Instance instance;
  EnvOptions options;
  int64_t B = 0, P = 0, N1 = 0;

  // Fixed for the batch.
  torch::Tensor dist;         ///< [B, N+1, N+1] Euclidean distances (torch norm, as the official envs)
  torch::Tensor depot_dist;   ///< [B, 1, N+1] distance of each node from the depot
  torch::Tensor closed;       ///< [B, 1, 1] f32 1 for closed routes, 0 for open
  torch::Tensor start_nodes;  ///< [B, P] (undefined without multi_start)

  // Dynamic.
  torch::Tensor current;      ///< [B, P] int64
  torch::Tensor length;       ///< [B, P] f32 length of the current route
  torch::Tensor time;         ///< [B, P] f32 time the current node's service ends
  torch::Tensor visited;      ///< [B, P, N+1] bool, protocol semantics for the depot
  torch::Tensor finished;     ///< [B, P] bool
  torch::Tensor feasible;     ///< [B, P, N+1] bool
  torch::Tensor unvisited;    ///< [B, P, N+1] bool
  torch::Tensor action_buffer;  ///< [B, P, capacity] int64; the first `steps` columns are valid
  int64_t steps = 0;

  /// [B, P] distances from each trajectory's node `from` to its node `to`.
  torch::Tensor pair_distance(const torch::Tensor& from, const torch::Tensor& to) const {
    return dist.view({B, N1 * N1}).gather(1, (from * N1 + to).view({B, -1})).view({B, P});
  }
  /// [B, P, N+1] distances from each trajectory's current node to every node.
  /// [B, P, N+1]: each trajectory's row of `dist` at its current node (whole rows copied, not a
  /// gather of B P (N+1) elements: 1 ms per step at N = 1000 against a tenth of that).
  torch::Tensor row_distances() const {
    const auto rows = current + torch::arange(B, current.options()).mul_(N1).unsqueeze(1);
    return dist.view({B * N1, N1}).index_select(0, rows.view(-1)).view({B, P, N1});
  }
  /// [B, P'] rows `index` of a per-trajectory tensor [B, P, ...] (along P).
  static torch::Tensor trajectories(const torch::Tensor& t, const torch::Tensor& index) {
    if (t.dim() == 2) return t.gather(1, index);
    auto shape = t.sizes().vec();
    shape[1] = index.size(1);
    auto expanded = index;
    for (int64_t d = 2; d < t.dim(); ++d) expanded = expanded.unsqueeze(d);
    return t.gather(1, expanded.expand(shape));
  }
  /// [B, P] value of a per-node [B, N+1] tensor at each trajectory's node `at`.
  static torch::Tensor at_node(const torch::Tensor& per_node, const torch::Tensor& at) { return per_node.gather(1, at); }
};

/// The step rules of one protocol. Implementations own their extra state (load counters).
class ProtocolRules {
 public:
  virtual ~ProtocolRules() = default;
  /// Trajectories per instance and their start nodes, given the options.
  virtual void choose_starts(EnvState& s) const = 0;
  /// Initial state at the depot (including any forced first move), masks computed.
  virtual void reset(EnvState& s) = 0;
  /// Applies the move from s.current to `action`, then recomputes the masks.
  virtual void step(EnvState& s, const torch::Tensor& action) = 0;
  /// The infeasibility terms of the current state (what the masks are made of).
  virtual std::vector<MaskTerm> explain(const EnvState& s) const = 0;
  virtual torch::Tensor context(const EnvState& s, ContextLayout layout) const = 0;
  /// Appends the protocol's own load counters (see Env::state_variables).
  virtual void append_counters(std::vector<std::pair<std::string, torch::Tensor>>& out) const = 0;
  /// A copy whose per-trajectory counters are the rows `index` [B, P'] of these (along P): the
  /// rules of Env::gather_trajectories's new state.
  virtual std::unique_ptr<ProtocolRules> gathered(const torch::Tensor& index) const = 0;
  /// Why each customer could not be served even by a route of its own: terms [B, 1, N+1], each
  /// column evaluated in the state where that customer is easiest to serve (see check_servable).
  virtual std::vector<MaskTerm> unservable(const EnvState& s) const = 0;
};

std::unique_ptr<ProtocolRules> make_mvmoe_rules();
std::unique_ptr<ProtocolRules> make_routefinder_rules();

/// Records `action` [B, P] as the next column of the action buffer (grows it as needed).
void record_action(EnvState& s, const torch::Tensor& action);

}  // namespace nco
