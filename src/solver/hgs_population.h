// The population of HGS (Vidal 2022): feasible and infeasible individuals in two subpopulations,
// each kept sorted by penalised cost and, when it outgrows mu + lambda, cut back to mu by
// removing clones first, then the worst "biased fitness" (rank by cost plus rank by diversity, so
// a good but redundant solution can go before a worse but different one). Parents are drawn by
// binary tournament on that fitness. Two prices adapt, each to its own share of the local
// search's first outputs: excess load or length so that about a fifth carry none, time warp so
// that about 65 % carry none.
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "solver/hgs_individual.h"
#include "solver/random.h"

namespace nco::solver {

class HgsPopulation {
 public:
  HgsPopulation(const HgsData& data, Random& random);

  /// Adds a copy of `individual`. `counts` says whether it is a first local-search output (those
  /// steer the penalty). True if it is the best feasible individual since the last restart.
  bool add(const HgsIndividual& individual, bool counts);
  /// A parent: the fitter of two members drawn at random from both subpopulations.
  const HgsIndividual& tournament();
  /// Raises (x1.2) or lowers (x0.85) each price where its share of the last 100 first outputs is
  /// more than 0.05 off its target (HgsParameters), and re-sorts the infeasible subpopulation at
  /// the new prices.
  void adapt_penalty();
  /// Empties both subpopulations (the best found so far is kept).
  void restart();

  Penalty penalty() const { return penalty_; }
  std::size_t size() const { return feasible_.size() + infeasible_.size(); }
  /// The best feasible individual ever added, if any.
  const std::optional<HgsIndividual>& best() const { return best_; }

 private:
  using Subpopulation = std::vector<std::unique_ptr<HgsIndividual>>;
  void update_fitness(Subpopulation& group) const;
  void remove_worst(Subpopulation& group);

  const HgsData& data_;
  Random& random_;
  Penalty penalty_;
  Subpopulation feasible_, infeasible_;
  std::deque<bool> recent_feasible_, recent_punctual_;  ///< no excess load or length; no time warp
  std::optional<HgsIndividual> best_;
  double best_since_restart_;
};

}  // namespace nco::solver
