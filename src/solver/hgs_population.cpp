#include "solver/hgs_population.h"

#include <algorithm>
#include <limits>

namespace nco::solver {

namespace {

constexpr double kCostTie = 1e-9;
constexpr double kPenaltyMin = 0.1, kPenaltyMax = 100000.0;
constexpr std::size_t kFeasibilityWindow = 100;

}  // namespace

HgsPopulation::HgsPopulation(const HgsData& data, Random& random)
    : data_(data),
      random_(random),
      // Vidal's start: about what a unit of excess load is worth in distance.
      // Time warp starts at one unit of distance per unit of time (Vidal et al. 2013).
      penalty_(std::clamp(data.max_leg / std::max(1e-12, data.max_demand), kPenaltyMin, 1000.0), 1.0),
      best_since_restart_(std::numeric_limits<double>::infinity()) {}

bool HgsPopulation::add(const HgsIndividual& individual, bool counts) {
  if (counts) {
    recent_feasible_.push_back(individual.excess == 0.0);
    if (recent_feasible_.size() > kFeasibilityWindow) recent_feasible_.pop_front();
    recent_punctual_.push_back(individual.warp == 0.0);
    if (recent_punctual_.size() > kFeasibilityWindow) recent_punctual_.pop_front();
  }
  Subpopulation& group = individual.feasible ? feasible_ : infeasible_;
  auto member = std::make_unique<HgsIndividual>(individual);
  member->proximity.clear();
  const int n = data_.problem.n;
  for (auto& other : group) {
    const double distance = broken_pairs_distance(*member, *other, n);
    auto near = [](const std::pair<double, const HgsIndividual*>& a, const std::pair<double, const HgsIndividual*>& b) {
      return a.first < b.first;
    };
    other->proximity.insert(std::upper_bound(other->proximity.begin(), other->proximity.end(), std::make_pair(distance, member.get()), near),
                            {distance, member.get()});
    member->proximity.insert(std::upper_bound(member->proximity.begin(), member->proximity.end(), std::make_pair(distance, other.get()), near),
                             {distance, other.get()});
  }
  std::size_t place = group.size();
  while (place > 0 && group[place - 1]->penalised > individual.penalised - kCostTie) --place;
  group.insert(group.begin() + static_cast<std::ptrdiff_t>(place), std::move(member));
  const auto& params = data_.parameters;
  if (group.size() > static_cast<std::size_t>(params.min_population + params.generation)) {
    while (group.size() > static_cast<std::size_t>(params.min_population)) remove_worst(group);
  }
  if (individual.feasible && individual.penalised < best_since_restart_ - kCostTie) {
    best_since_restart_ = individual.penalised;
    if (!best_ || individual.distance < best_->distance - kCostTie) {
      best_ = individual;
      best_->proximity.clear();
    }
    return true;
  }
  return false;
}

void HgsPopulation::update_fitness(Subpopulation& group) const {
  const std::size_t size = group.size();
  if (size == 1) {
    group[0]->biased_fitness = 0.0;
    return;
  }
  // Members are sorted by cost, so the index is the cost rank; the diversity rank orders them by
  // decreasing mean distance to their closest neighbours.
  std::vector<std::pair<double, std::size_t>> diversity(size);
  for (std::size_t i = 0; i < size; ++i) diversity[i] = {-group[i]->mean_distance_to_closest(data_.parameters.close), i};
  std::sort(diversity.begin(), diversity.end());
  const double elite_share = static_cast<double>(data_.parameters.elite) / static_cast<double>(size);
  for (std::size_t rank = 0; rank < size; ++rank) {
    const double diversity_rank = static_cast<double>(rank) / static_cast<double>(size - 1);
    const double cost_rank = static_cast<double>(diversity[rank].second) / static_cast<double>(size - 1);
    HgsIndividual& member = *group[diversity[rank].second];
    member.biased_fitness = size <= static_cast<std::size_t>(data_.parameters.elite) ? cost_rank
                                                                                     : cost_rank + (1.0 - elite_share) * diversity_rank;
  }
}

void HgsPopulation::remove_worst(Subpopulation& group) {
  update_fitness(group);
  // Never the cheapest (index 0); clones (distance 0 to the nearest) before anything else.
  std::size_t worst = 1;
  bool worst_is_clone = false;
  double worst_fitness = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < group.size(); ++i) {
    const bool clone = group[i]->mean_distance_to_closest(1) < 1e-12;
    if ((clone && !worst_is_clone) || (clone == worst_is_clone && group[i]->biased_fitness > worst_fitness)) {
      worst = i;
      worst_is_clone = clone;
      worst_fitness = group[i]->biased_fitness;
    }
  }
  const HgsIndividual* gone = group[worst].get();
  for (auto& other : group) {
    auto& list = other->proximity;
    list.erase(std::remove_if(list.begin(), list.end(), [&](const auto& entry) { return entry.second == gone; }), list.end());
  }
  group.erase(group.begin() + static_cast<std::ptrdiff_t>(worst));
}

const HgsIndividual& HgsPopulation::tournament() {
  update_fitness(feasible_);
  update_fitness(infeasible_);
  auto draw = [&]() -> const HgsIndividual& {
    const int k = random_.below(static_cast<int>(size()));
    return k < static_cast<int>(feasible_.size()) ? *feasible_[static_cast<std::size_t>(k)]
                                                  : *infeasible_[static_cast<std::size_t>(k) - feasible_.size()];
  };
  const HgsIndividual& a = draw();
  const HgsIndividual& b = draw();
  return a.biased_fitness < b.biased_fitness ? a : b;
}

void HgsPopulation::adapt_penalty() {
  if (recent_feasible_.empty()) return;
  // Each price towards its own target share: excess load or length towards Vidal's fifth, time
  // warp towards 65 % (PyVRP has aimed every price at 43 %, 65 % and lately 90 % of its outputs).
  // Why the warp price aims higher: where the best tours sit at a window's edge, a fifth of punctual
  // outputs is met at a warp price of 2-9, and at that price HGS settled in a dearer basin. On
  // RouteFinder's OVRPBTW50 instance 955 it ended 3.1 % above SISR on six seeds of six, on VRPTW50
  // instance 974 4.5 % above on three of six; aimed at 43 % or 65 % it found SISR's tours in all
  // 24 runs. On 30 other instances of each of eight time-window files (5 CPU s) 65 % left the
  // N = 50 ones unchanged and made 28 of the 120 at N = 100 cheaper and one dearer (43 %: 19 and
  // 7); results/solver_pyvrp/warp_target_probe/.
  const HgsParameters& params = data_.parameters;
  auto adapt = [&](double& price, const std::deque<bool>& recent, double target) {
    const double share =
        static_cast<double>(std::count(recent.begin(), recent.end(), true)) / static_cast<double>(recent.size());
    if (share < target - 0.05) {
      price = std::min(price * 1.2, kPenaltyMax);
    } else if (share > target + 0.05) {
      price = std::max(price * 0.85, kPenaltyMin);
    }
  };
  adapt(penalty_.load, recent_feasible_, params.target_feasible);
  if (data_.has_tw) adapt(penalty_.warp, recent_punctual_, params.target_punctual);
  for (auto& member : infeasible_) member->reprice(penalty_);
  std::stable_sort(infeasible_.begin(), infeasible_.end(),
                   [](const auto& a, const auto& b) { return a->penalised < b->penalised; });
}

void HgsPopulation::restart() {
  feasible_.clear();
  infeasible_.clear();
  best_since_restart_ = std::numeric_limits<double>::infinity();
}

}  // namespace nco::solver
