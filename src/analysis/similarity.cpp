#include "analysis/similarity.h"

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "models/decoder.h"
#include "models/policy.h"

namespace nco::train {

namespace {

// Keeps the decoder's state embedding of every step while in scope.
class StateRecording {
 public:
  explicit StateRecording(model::DecoderImpl& decoder) : decoder_(decoder) { decoder_.record_state(true); }
  ~StateRecording() { decoder_.record_state(false); }
  StateRecording(const StateRecording&) = delete;
  StateRecording& operator=(const StateRecording&) = delete;

 private:
  model::DecoderImpl& decoder_;
};

model::RolloutOptions greedy(const SimilarityOptions& o) {
  model::RolloutOptions r;
  r.decode = model::Decode::Greedy;
  r.env = o.env;
  r.gen = at::make_generator<at::CPUGeneratorImpl>(o.seed);
  return r;
}

// An internal invariant (a bug if it fails, never bad input).
void require(bool ok, const char* what) {
  if (!ok) throw Error(what);
}

double mean_or_nan(double sum, double count) { return count > 0 ? sum / count : std::nan(""); }

}  // namespace

std::vector<int64_t> best_starts(const at::Tensor& cost) {
  const auto c = cost.to(torch::kDouble).contiguous();
  const auto a = c.accessor<double, 2>();
  std::vector<int64_t> best(static_cast<std::size_t>(c.size(0)), 0);
  for (int64_t b = 0; b < c.size(0); ++b) {
    for (int64_t p = 1; p < c.size(1); ++p) {
      if (a[b][p] < a[b][best[static_cast<std::size_t>(b)]]) best[static_cast<std::size_t>(b)] = p;
    }
  }
  return best;
}

at::Tensor gaussian_similarity(const at::Tensor& state, const at::Tensor& nodes, double gamma) {
  require(state.dim() == 3 && nodes.dim() == 3 && state.size(0) == nodes.size(0) && state.size(2) == nodes.size(2),
            "gaussian_similarity: state (B, P, d) and nodes (B, N+1, d) expected");
  const auto diff = state.unsqueeze(2) - nodes.unsqueeze(1);  // (B, P, N+1, d)
  return torch::exp(-gamma * diff.pow(2).sum(3));
}

SimilarityMatrix similarity_matrix(model::RoutingModelImpl& model, const Instance& instance, const SimilarityOptions& o) {
  if (instance.batch() != 1) {
    throw Error("similarity_matrix: one instance at a time, got " + std::to_string(instance.batch()));
  }
  torch::InferenceMode inference;
  model.eval();
  StateRecording recording(model.light_decoder());
  std::vector<at::Tensor> step_similarity, step_action;  // per decoding step: (P, N+1), (P)
  auto options = greedy(o);
  options.observe = [&](const Env&, const at::Tensor&, const at::Tensor& action) {
    step_similarity.push_back(gaussian_similarity(model.light_decoder().last_state(), model.node_embeddings(), o.gamma)[0]);
    step_action.push_back(action[0].clone());
  };
  const model::Rollout r = model::rollout(model, instance, options);
  const int64_t starts = r.cost.size(1);
  if (o.start >= starts) {
    throw ConfigError("start " + std::to_string(o.start) + ": the instance has " + std::to_string(starts) +
                      " POMO starts (0.." + std::to_string(starts - 1) + ")");
  }
  SimilarityMatrix m;
  m.start = o.start >= 0 ? o.start : best_starts(r.cost)[0];
  m.cost = r.cost[0][m.start].item<double>();
  const auto actions = r.actions[0][m.start].contiguous();
  const auto* a = actions.data_ptr<int64_t>();
  const int64_t length = actions.size(0), n = instance.size();

  std::vector<int64_t> position(static_cast<std::size_t>(n + 1), -1);  // node -> index in the visiting order
  int64_t last = length - 1;
  while (last > 0 && a[last] == 0) --last;  // trailing depot stays of a finished trajectory
  for (int64_t t = 1; t <= last; ++t) {
    m.tour.push_back(a[t]);
    if (a[t] == 0) continue;
    position[static_cast<std::size_t>(a[t])] = static_cast<int64_t>(m.customers.size());
    m.customers.push_back(a[t]);
  }
  m.tour.push_back(0);
  require(m.n() == n, "similarity_matrix: the tour does not visit every customer once");

  m.values.assign(static_cast<std::size_t>(n * n), std::nan(""));
  // Decoding step k chose actions[k + 2]: the env's first step is the depot, its second the
  // forced POMO start.
  for (std::size_t k = 0; k < step_action.size(); ++k) {
    const int64_t node = step_action[k][m.start].item<int64_t>();
    require(node == a[k + 2], "similarity_matrix: observed and returned actions differ");
    if (node == 0) continue;
    const int64_t row = position[static_cast<std::size_t>(node)];
    const auto s = step_similarity[k][m.start].to(torch::kDouble).contiguous();
    const auto* sv = s.data_ptr<double>();
    for (int64_t j = row; j < n; ++j) {
      m.values[static_cast<std::size_t>(row * n + j)] = sv[m.customers[static_cast<std::size_t>(j)]];
    }
  }
  return m;
}

std::vector<SimilarityStats> similarity_statistics(model::RoutingModelImpl& model, const Instance& instances,
                                                   const SimilarityOptions& o) {
  torch::InferenceMode inference;
  model.eval();
  StateRecording recording(model.light_decoder());

  // Running sums per trajectory (B, P), and how many steps each one counts.
  enum Sum { kSteps, kUnvisited, kChosen, kRank, kRankFraction, kRankSteps, kFeasible, kFeasibleSteps, kHidden, kHiddenSteps, kSums };
  std::vector<at::Tensor> sums;
  auto options = greedy(o);
  options.observe = [&](const Env& env, const at::Tensor&, const at::Tensor& action) {
    const auto s = gaussian_similarity(model.light_decoder().last_state(), model.node_embeddings(), o.gamma).to(torch::kDouble);
    if (sums.empty()) {
      for (int k = 0; k < kSums; ++k) sums.push_back(torch::zeros(action.sizes(), torch::kDouble));
    }
    const auto customers = s.slice(2, 1);
    const auto unvisited = env.unvisited().slice(2, 1);
    const auto feasible = env.feasible().slice(2, 1) & unvisited;
    const auto hidden = unvisited & ~env.feasible().slice(2, 1);
    const auto counts = [](const at::Tensor& mask) { return mask.sum(2).to(torch::kDouble); };
    const auto mean_over = [&](const at::Tensor& mask) { return (customers * mask).sum(2) / counts(mask).clamp_min(1); };
    const auto chosen = s.gather(2, action.unsqueeze(2)).squeeze(2);
    const auto above = ((customers > chosen.unsqueeze(2)) & unvisited).sum(2).to(torch::kDouble);
    const auto active = (action > 0).to(torch::kDouble);  // a customer is chosen (not a depot return, not done)
    const auto u = counts(unvisited), f = counts(feasible), h = counts(hidden);
    const auto ranked = active * (u > 1).to(torch::kDouble);
    sums[kSteps] += active;
    sums[kUnvisited] += active * mean_over(unvisited);
    sums[kChosen] += active * chosen;
    sums[kRank] += active * (above + 1);
    sums[kRankFraction] += ranked * above / (u - 1).clamp_min(1);
    sums[kRankSteps] += ranked;
    sums[kFeasible] += active * mean_over(feasible);
    sums[kFeasibleSteps] += active * (f > 0).to(torch::kDouble);
    sums[kHidden] += active * mean_over(hidden);
    sums[kHiddenSteps] += active * (h > 0).to(torch::kDouble);
  };
  const model::Rollout r = model::rollout(model, instances, options);
  const auto best = best_starts(r.cost);
  std::vector<SimilarityStats> out(best.size());
  for (std::size_t b = 0; b < best.size(); ++b) {
    const int64_t p = best[b];
    const auto v = [&](Sum k) { return sums.empty() ? 0.0 : sums[k][static_cast<int64_t>(b)][p].item<double>(); };
    SimilarityStats& st = out[b];
    st.steps = static_cast<int64_t>(v(kSteps));
    st.unvisited = mean_or_nan(v(kUnvisited), v(kSteps));
    st.chosen = mean_or_nan(v(kChosen), v(kSteps));
    st.chosen_rank = mean_or_nan(v(kRank), v(kSteps));
    st.chosen_rank_fraction = mean_or_nan(v(kRankFraction), v(kRankSteps));
    st.feasible = mean_or_nan(v(kFeasible), v(kFeasibleSteps));
    st.hidden = mean_or_nan(v(kHidden), v(kHiddenSteps));
    st.cost = r.cost[static_cast<int64_t>(b)][p].item<double>();
  }
  return out;
}

}  // namespace nco::train
