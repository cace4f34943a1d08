#include "search/sgbs.h"

#include <torch/types.h>
#include <torch/utils.h>

#include <limits>
#include <string>

#include "core/error.h"
#include "models/decoder.h"
#include "models/row_argmax.h"
#include "search/best_tours.h"
#include "search/pomo_start.h"

namespace nco::search {

namespace {

// [B, n * k]: beam node j's index repeated k times in a row (children of one node side by side).
at::Tensor repeated_parents(int64_t batch, int64_t n, int64_t k) {
  return torch::arange(n, torch::kLong).repeat_interleave(k).unsqueeze(0).expand({batch, n * k}).contiguous();
}

// The beam's candidates: the next node of each and the beam node it extends, with the reward it
// is ranked by (-inf for a redundant child, which the beam keeps only for want of others).
struct Candidates {
  at::Tensor reward, next, parent;

  void append(const at::Tensor& r, const at::Tensor& n, const at::Tensor& p) {
    reward = reward.defined() ? torch::cat({reward, r}, 1) : r;
    next = next.defined() ? torch::cat({next, n}, 1) : n;
    parent = parent.defined() ? torch::cat({parent, p}, 1) : p;
  }
};

// The children of ranks [from, from + children) of every beam node, each completed greedily:
// candidates ranked by their simulation's reward (redundant children, those the mask rules out
// and replaced by the greedy child, by -inf). Every finished simulation is offered to `best`.
Candidates simulate_children(model::RoutingModelImpl& model, const Env& beam, const at::Tensor& ordered_prob,
                             const at::Tensor& ordered_node, int64_t from, int64_t children, BestTours& best, int64_t& calls) {
  const int64_t b = beam.batch(), beta = beam.pomo();
  const auto greedy = ordered_node.select(2, 0);
  auto next = greedy.unsqueeze(2).expand({b, beta, children}).clone();
  auto valid = torch::zeros({b, beta, children}, torch::kBool);
  const int64_t ranks = std::min(children, ordered_node.size(2) - from);
  if (ranks > 0) {
    const auto prob = ordered_prob.slice(2, from, from + ranks), node = ordered_node.slice(2, from, from + ranks);
    valid.slice(2, 0, ranks).copy_(prob > 0);
    next.slice(2, 0, ranks).copy_(torch::where(prob > 0, node, next.slice(2, 0, ranks)));
  }
  const auto flat_next = next.view({b, beta * children}), flat_valid = valid.view({b, beta * children});
  const auto parents = repeated_parents(b, beta, children);
  Env simulation = beam.gather_trajectories(parents);
  simulation.step(flat_next);
  greedy_to_end(model, simulation, calls);
  best.offer(simulation.cost(), simulation.actions(), flat_valid);
  Candidates c;
  c.append(simulation.reward().masked_fill(~flat_valid, -std::numeric_limits<float>::infinity()), flat_next, parents);
  return c;
}

}  // namespace

void beam_search(model::RoutingModelImpl& model, const Env& started, const at::Tensor& start_reward, const SgbsOptions& options,
                 BestTours& best, SearchOutcome& out) {
  int64_t& calls = out.decoder_calls;
  const int64_t b = started.batch(), beta = std::min(options.beam, started.pomo());
  // The beam starts at the beta starts whose tours are best (ranked as the published code ranks
  // them: by reward, descending, with torch's sort).
  const auto top_starts = std::get<1>(start_reward.sort(1, /*descending=*/true)).slice(1, 0, beta);
  Env beam = started.gather_trajectories(top_starts.contiguous());
  at::Tensor beam_reward;  // [B, beta] the reward each beam node was kept for
  const int64_t limit = 2 * beam.nodes() + 2;
  for (bool first = true; !beam.done(); first = false) {
    if (beam.steps() > limit) throw Error("sgbs: the beam did not finish within " + std::to_string(limit) + " steps");
    const auto probs = model.next_probs(beam);
    ++calls;
    const auto [ordered_prob, ordered_node] = probs.sort(2, /*descending=*/true);
    const auto greedy = ordered_node.select(2, 0);  // [B, beta]
    // The first step simulates the greedy children too (no node has a reward yet); later ones
    // only the others, the greedy child inheriting its parent's reward. gamma = 1: greedy alone.
    const int64_t from = first ? 0 : 1;
    const int64_t children = first ? std::max<int64_t>(options.expansion - 1, 1) : options.expansion - 1;
    Candidates candidates;
    if (children > 0) candidates = simulate_children(model, beam, ordered_prob, ordered_node, from, children, best, calls);
    if (!first) {
      candidates.append(beam_reward, greedy, torch::arange(beta, torch::kLong).unsqueeze(0).expand({b, beta}));
    }
    const auto [sorted_reward, order] = candidates.reward.sort(1, /*descending=*/true);
    beam_reward = sorted_reward.slice(1, 0, beta);
    const auto kept = order.slice(1, 0, beta);
    beam = beam.gather_trajectories(candidates.parent.gather(1, kept));
    beam.step(candidates.next.gather(1, kept));
  }
  out.final_beam_cost = beam.cost();
  out.final_beam_actions = beam.actions();
  out.final_cost = std::get<0>(out.final_beam_cost.min(1));
  best.offer(beam.cost(), beam.actions());
}

void check_sgbs_options(const model::RoutingModelImpl& model, const SgbsOptions& options) {
  if (options.beam < 1) throw ConfigError("sgbs: the beam width must be at least 1 (got " + std::to_string(options.beam) + ")");
  if (options.expansion < 1) {
    throw ConfigError("sgbs: the expansion must be at least 1 (got " + std::to_string(options.expansion) + ")");
  }
  if (!model::eval_chunks_independent(model.config())) {
    throw ConfigError("sgbs: backbone " + model.config().backbone + " decodes a batch as a whole; a beam search needs rows "
                      "that decode on their own");
  }
}

SearchOutcome sgbs(model::RoutingModelImpl& model, const Instance& instance, const SgbsOptions& options,
                   const model::RolloutOptions& rollout) {
  check_sgbs_options(model, options);
  c10::InferenceMode inference;
  SearchOutcome out;
  model.light_decoder().set_factored(rollout.factored);
  model.set_arithmetic(rollout.arithmetic);
  model.begin(instance, rollout.gen);
  // The greedy POMO rollout from every start: the search's starting point and its first tours.
  const PomoStart pomo = greedy_pomo(model, instance, rollout.env, out.decoder_calls);
  BestTours best(pomo.greedy.batch(), 2 * pomo.greedy.nodes() + 4);
  const auto pomo_cost = pomo.greedy.cost();
  best.offer(pomo_cost, pomo.greedy.actions());
  out.greedy_cost = std::get<0>(pomo_cost.min(1));
  beam_search(model, pomo.started, pomo.greedy.reward(), options, best, out);
  out.cost = best.cost();
  out.actions = best.actions();
  return out;
}

}  // namespace nco::search
