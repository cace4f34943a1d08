#include "analysis/mask_stats.h"

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>

#include "core/error.h"
#include "models/policy.h"
#include "analysis/similarity.h"

namespace nco::train {

namespace {

// Rules that say nothing about the customers: visited ones are not counted anyway, and "depot"
// concerns the depot's own entry.
bool customer_rule(const std::string& rule) { return rule != "visited" && rule != "depot"; }

double share_or_nan(double sum, double count) { return count > 0 ? sum / count : std::nan(""); }

}  // namespace

at::Tensor tour_rows(const SolutionSet& solutions) {
  std::size_t longest = 0;
  for (const auto& tour : solutions.tours) longest = std::max(longest, tour.size());
  auto rows = torch::zeros({solutions.num(), static_cast<int64_t>(longest) + 2}, torch::kLong);
  auto a = rows.accessor<int64_t, 2>();
  for (int64_t b = 0; b < solutions.num(); ++b) {
    const auto& tour = solutions.tours[static_cast<std::size_t>(b)];
    for (std::size_t k = 0; k < tour.size(); ++k) a[b][static_cast<int64_t>(k) + 1] = tour[k];
  }
  return rows;
}

at::Tensor best_greedy_tours(model::RoutingModelImpl& model, const Instance& instances, const EnvOptions& env, uint64_t seed) {
  torch::InferenceMode inference;
  model.eval();
  model::RolloutOptions o;
  o.env = env;
  o.gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  const model::Rollout r = model::rollout(model, instances, o);
  const auto best = best_starts(r.cost);
  const auto index = torch::tensor(best, torch::kLong);
  return r.actions.gather(1, index.view({-1, 1, 1}).expand({-1, 1, r.actions.size(2)})).squeeze(1);
}

MaskReport mask_statistics(const Instance& instances, const at::Tensor& tours, EnvOptions env_options) {
  const int64_t b = instances.batch(), n = instances.size();
  if (tours.dim() != 2 || tours.size(0) != b) {
    throw DataError(instances.source + ": " + std::to_string(tours.dim() == 2 ? tours.size(0) : 0) + " tours for " +
                    std::to_string(b) + " instances");
  }
  if (tours.numel() > 0 && (tours.min().item<int64_t>() < 0 || tours.max().item<int64_t>() > n)) {
    throw DataError(instances.source + ": a tour names a node outside 0.." + std::to_string(n));
  }
  env_options.multi_start = false;
  env_options.pomo_size = 1;
  Env env(instances, env_options);

  MaskReport report;
  at::Tensor states, hidden_fraction, unvisited_sum, hidden_sum;
  std::vector<at::Tensor> rule_sums;
  for (int64_t t = 1; t < tours.size(1); ++t) {
    const auto unvisited = env.unvisited().slice(2, 1).select(1, 0);  // (B, N) customers
    const auto hidden = unvisited & ~env.feasible().slice(2, 1).select(1, 0);
    const auto u = unvisited.sum(1).to(torch::kDouble);
    const auto counted = (u > 0).to(torch::kDouble) * (~env.finished().select(1, 0)).to(torch::kDouble);
    const auto share = [&](const at::Tensor& mask) { return counted * mask.sum(1).to(torch::kDouble) / u.clamp_min(1); };
    const auto terms = env.explain();
    if (report.rules.empty() && !states.defined()) {
      for (const auto& term : terms) {
        if (customer_rule(term.rule)) report.rules.push_back(term.rule);
      }
      states = torch::zeros({b}, torch::kDouble);
      hidden_fraction = torch::zeros_like(states);
      unvisited_sum = torch::zeros_like(states);
      hidden_sum = torch::zeros_like(states);
      rule_sums.assign(report.rules.size(), at::Tensor());
      for (auto& r : rule_sums) r = torch::zeros_like(states);
    }
    states += counted;
    hidden_fraction += share(hidden);
    unvisited_sum += counted * u;
    hidden_sum += counted * hidden.sum(1).to(torch::kDouble);
    std::size_t k = 0;
    for (const auto& term : terms) {
      if (!customer_rule(term.rule)) continue;
      rule_sums[k++] += share(term.blocked.slice(2, 1).select(1, 0) & unvisited);
    }
    env.step(tours.slice(1, t, t + 1).contiguous());
  }
  report.instances.resize(static_cast<std::size_t>(b));
  for (int64_t i = 0; i < b; ++i) {
    MaskStats& s = report.instances[static_cast<std::size_t>(i)];
    if (!states.defined()) continue;
    const double count = states[i].item<double>();
    s.states = static_cast<int64_t>(count);
    s.hidden_fraction = share_or_nan(hidden_fraction[i].item<double>(), count);
    s.unvisited = share_or_nan(unvisited_sum[i].item<double>(), count);
    s.hidden = share_or_nan(hidden_sum[i].item<double>(), count);
    for (const auto& r : rule_sums) s.rule_fraction.push_back(share_or_nan(r[i].item<double>(), count));
  }
  return report;
}

}  // namespace nco::train
