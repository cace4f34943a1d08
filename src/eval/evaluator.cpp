#include "eval/evaluator.h"

#include <torch/types.h>
#include <torch/utils.h>

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <optional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/instance_files.h"
#include "envs/checker.h"
#include "envs/generator.h"
#include "models/policy.h"
#include "search/eas.h"
#include "search/row_draws.h"
#include "search/sgbs.h"
#include "search/sgbs_eas.h"
#include "solver/solve_set.h"
#include "eval/solver_replay.h"
#include "runtime/distributed.h"
#include "eval/light_eval_shards.h"
#include "runtime/thread_layout.h"

namespace nco::train {

namespace {

struct RawDataset {
  InstanceSet instances;
  std::optional<SolutionSet> references;
  double cost_scale = 1.0, cost_rounding_scale = 0.0;
};

RawDataset read_files(const DatasetSpec& spec, Protocol protocol) {
  if (!file_exists(spec.data)) throw DataError(spec.data + ": no such file (dataset " + spec.name + ")");
  std::string reference = spec.reference;
  if (!reference.empty() && !file_exists(reference)) {
    if (!spec.reference_optional) throw DataError(reference + ": no such file (reference of dataset " + spec.name + ")");
    reference.clear();
  }
  const InstanceFormat& format = instance_format_of(spec.data);
  InstanceFileOptions o;
  o.protocol = protocol;
  if (!format.records_variant) o.variant = spec.variant;
  o.reference = reference;
  InstanceFile file = read_instance_file(spec.data, o);
  RawDataset raw;
  raw.instances = std::move(file.instances);
  raw.references = std::move(file.references);
  raw.cost_scale = file.cost_scale;
  raw.cost_rounding_scale = file.cost_rounding_scale;
  return raw;
}

// A sampling task's own stream: which worker runs a task never changes what it draws.
at::Generator task_generator(int64_t seed, int64_t task) {
  return at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(seed) * 0x9E3779B97F4A7C15ull +
                                                  static_cast<uint64_t>(task) + 1);
}

// The tour of one action row [0, start, ..., 0, 0] in the solution encoding.
std::vector<int> tour_of(const int64_t* actions, int64_t length) {
  std::vector<int64_t> raw(actions, actions + length);
  const auto canonical = canonical_tour(raw);
  return std::vector<int>(canonical.begin(), canonical.end());
}

// Runs the classical solver from each instance's best decoded tour (this rank's block of the
// instances) and returns the improved env costs, in the env's units, zero outside the block.
at::Tensor improve_tours(const LoadedDataset& data, const EvalConfig& config, const std::vector<std::vector<int>>& tours,
                         int world, int rank) {
  const Instance& all = data.instances;
  const int64_t total = all.batch();
  const int64_t begin = total * rank / world, end = total * (rank + 1) / world;
  auto improved = torch::zeros({total}, torch::kDouble);
  if (begin == end) return improved;
  const Instance block = all.slice(begin, end);
  InstanceSet set = block.to_set(Instance::DemandUnits::Normalised);
  set.source = all.source;
  solver::SetSearch how;
  how.options.time_limit = config.improve_seconds;
  how.options.iterations = config.improve_iterations;
  how.options.method = config.improve_method;
  how.options.seed = static_cast<uint64_t>(config.seed);
  how.jobs = worker_count(config.threads);
  how.first_index = data.first_index + begin;
  how.cost_rounding_scale = data.cost_rounding_scale;
  const std::vector<std::vector<int>> starts(tours.begin() + begin, tours.begin() + end);
  const auto results = solver::solve_set(set, how, starts);
  const SolverReplay replay = replay_solver_results(block, set, results, data.cost_rounding_scale);
  if (replay.failure) {
    throw Error(all.source + ": instance " + std::to_string(data.first_index + begin + replay.failure->index) +
                ": the improved tour fails the env's " + replay.failure->rule + " rule (a bug of the solver's judge)");
  }
  for (int64_t i = 0; i < end - begin; ++i) improved[begin + i] = replay.solutions.costs[static_cast<std::size_t>(i)];
  return improved;
}

std::string variant_label(const std::vector<Variant>& variants) {
  if (variants.empty()) return "";
  for (const auto& v : variants) {
    if (v != variants.front()) return "mixed";
  }
  return variants.front().name();
}

}  // namespace

LoadedDataset load_dataset(const DatasetSpec& spec, Protocol protocol, const EvalConfig& config) {
  LoadedDataset out;
  out.spec = spec;
  out.first_index = config.offset;
  if (spec.generated_size > 0) {
    auto gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config.seed));
    GeneratorOptions g;
    g.protocol = protocol;
    g.size = spec.generated_size;
    g.capacity = spec.generated_capacity;
    const int64_t total = config.offset + (config.num > 0 ? config.num : config.generated_num);
    out.instances = generate(g, *spec.variant, total, gen).slice(config.offset, total);
    out.instances.source = "generated " + spec.name + " (seed " + std::to_string(config.seed) + ")";
  } else {
    RawDataset raw = read_files(spec, protocol);
    if (raw.references && raw.references->num() != raw.instances.num) {
      throw DataError(raw.references->source + ": " + std::to_string(raw.references->num()) + " reference solutions for the " +
                      std::to_string(raw.instances.num) + " instances of " + spec.data);
    }
    if (config.offset >= raw.instances.num) {
      throw ConfigError("eval.offset " + std::to_string(config.offset) + " is past the end of " + spec.data + " (" +
                        std::to_string(raw.instances.num) + " instances)");
    }
    const int64_t count = config.num > 0 ? std::min(config.num, raw.instances.num - config.offset) : -1;
    out.instances = Instance::from_set(raw.instances.slice(config.offset, count));
    if (raw.references) out.references = raw.references->slice(config.offset, count);
    out.cost_scale = raw.cost_scale;
    out.cost_rounding_scale = raw.cost_rounding_scale;
  }
  out.variant = variant_label(out.instances.variants());
  check_servable(out.instances);
  // Replay the reference tours: a gap to a tour the env refuses is a gap to something the model
  // may not produce, and the report shows both gaps (every tour, and the accepted ones only).
  if (out.references && out.references->num() == out.instances.batch() &&
      std::none_of(out.references->tours.begin(), out.references->tours.end(), [](const auto& t) { return t.empty(); })) {
    out.reference_refused.assign(static_cast<std::size_t>(out.instances.batch()), 0);
    for (const auto& r : check_solutions(out.instances, *out.references)) {
      out.reference_refused[static_cast<std::size_t>(r.index)] = !r.feasible;
    }
  }
  return out;
}

namespace {

/// How a dataset's decoding is cut into tasks of (a chunk of instances, a group of their
/// augmentations), and which of them this rank runs.
///
/// The tasks run on single-threaded workers with one model replica each. An augmented instance is
/// decoded on its own, whatever else its batch holds, so the cut changes no result; tasks are made
/// small enough to give every worker one. A model that couples a batch (MVMoE-L's draws) decodes
/// whole chunks in order from one generator instead, each chunk's rows split over the workers when
/// decoding greedily (light_eval_shards.h: the same result; sampling draws per row, so it stays whole).
struct TaskPlan {
  bool independent = true, sampling = false;
  int workers = 1, shard_workers = 1;
  int world = 1, rank = 0;  ///< ranks of a sharded evaluation: each takes every world-th task
  int64_t total = 0, aug = 8, chunk = 1, groups = 1, per_group = 8, tasks = 0;
  std::vector<int64_t> mine;  ///< this rank's tasks
};

TaskPlan plan_tasks(const model::RoutingModelImpl& model, const Instance& all, const EvalConfig& config,
                    Communicator* communicator) {
  TaskPlan p;
  p.total = all.batch();
  p.aug = config.aug;
  p.independent = model::eval_chunks_independent(model.config());
  p.sampling = config.decode == EvalConfig::Decode::Sampling;
  p.workers = p.independent ? worker_count(config.threads) : 1;
  p.shard_workers = p.independent || p.sampling ? 1 : worker_count(config.threads);
  p.world = p.independent && communicator ? communicator->world() : 1;
  p.rank = p.world > 1 ? communicator->rank() : 0;
  p.chunk = config.chunk_instances(all.size());
  if (p.independent) {
    // Cache-sized tasks (measured 1.5x faster than memory-sized chunks at N = 50), enough of them
    // for every worker; an instance too large for one task has its augmentations split.
    const int64_t per_instance = config.instance_elements(all.size());
    p.chunk = std::min(p.chunk, std::max<int64_t>(1, config.task_elements / per_instance));
    const int64_t parallel = p.workers * p.world;
    if (parallel > 1) p.chunk = std::min(p.chunk, (p.total + parallel - 1) / parallel);
    while (p.groups < p.aug && per_instance / p.groups > config.task_elements) p.groups *= 2;
  }
  const int64_t chunks = (p.total + p.chunk - 1) / p.chunk;
  while (p.independent && chunks * p.groups < p.workers * p.world && p.groups < p.aug) p.groups *= 2;
  p.per_group = p.aug / p.groups;
  p.tasks = chunks * p.groups;
  for (int64_t t = p.rank; t < p.tasks; t += p.world) p.mine.push_back(t);
  return p;
}

/// The models the workers decode with (the model itself and replicas) and their options.
struct Decoders {
  std::vector<std::shared_ptr<model::RoutingModelImpl>> replicas;  ///< [0] unused: worker 0 runs the model
  std::vector<model::RoutingModelImpl*> shard_models;              ///< MVMoE-L's row shards
  std::vector<model::RolloutOptions> options;                      ///< per worker
};

Decoders make_decoders(model::RoutingModelImpl& model, const TaskPlan& p, const LoadedDataset& data, const EvalConfig& config) {
  Decoders d;
  const auto used = static_cast<std::size_t>(
      std::max<int64_t>(p.shard_workers, std::min<int64_t>(p.workers, static_cast<int64_t>(p.mine.size()))));
  d.replicas.resize(used);
  for (std::size_t w = 1; w < used; ++w) d.replicas[w] = model::replicate(model);
  for (int w = 0; w < p.shard_workers; ++w) d.shard_models.push_back(w == 0 ? &model : d.replicas[static_cast<std::size_t>(w)].get());
  d.options.resize(used);
  for (auto& o : d.options) {
    o.env.pomo_size = config.pomo_size;
    o.env.cost_rounding_scale = data.cost_rounding_scale;
    o.gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config.seed));
    o.factored = config.factored_decoding;
    o.arithmetic = config.fast_attention ? model::DecoderArithmetic::Fast : model::DecoderArithmetic::Official;
  }
  return d;
}

/// The best tour over the POMO starts of every row, best over `rounds` rollouts (sampling), and,
/// where `longest` > 0, its actions zero-padded to that length.
struct BestOfRounds {
  at::Tensor cost, actions;
  int64_t steps = 0;
};

BestOfRounds best_of_rounds(const std::function<model::Rollout()>& rollout, int64_t rounds, int64_t longest) {
  BestOfRounds best;
  for (int64_t round = 0; round < rounds; ++round) {
    const model::Rollout r = rollout();
    best.steps += r.steps;
    const auto [cost, start] = r.cost.min(1);
    at::Tensor actions;
    if (longest > 0) {
      const int64_t t = r.actions.size(2);
      if (t > longest) throw Error("a rollout of " + std::to_string(t) + " steps exceeds the evaluator's bound");
      actions = torch::zeros({cost.size(0), longest}, torch::kLong);
      actions.slice(1, 0, t).copy_(r.actions.gather(1, start.view({-1, 1, 1}).expand({-1, 1, t})).squeeze(1));
    }
    if (round == 0) {
      best.cost = cost;
      best.actions = actions;
      continue;
    }
    const auto better = cost < best.cost;
    best.cost = torch::where(better, cost, best.cost);
    if (actions.defined()) best.actions = torch::where(better.unsqueeze(1), actions, best.actions);
  }
  return best;
}

/// Which rows a task's search holds: row r of its input is instance `first_instance + r % instances`
/// under augmentation `first_augmentation + r / instances` (augment8 is augmentation-major).
struct SearchRows {
  int64_t first_instance = 0, instances = 1, first_augmentation = 0, augmentations = 1;
};

/// eval.search: the method's search of one task's rows, from the rollout options of its worker.
/// Its draws come from one stream per (instance, augmentation) under eval.seed, and its time
/// budget is the task's share of instances: how the work is cut changes no iteration-budget result.
search::SearchOutcome run_search(model::RoutingModelImpl& model, const Instance& input, const EvalConfig& config,
                                 const model::RolloutOptions& options, const SearchRows& rows) {
  const search::SgbsOptions sgbs{config.search_beam, config.search_expansion};
  auto eas_options = [&](search::EasOptions o) {
    o.iterations = config.search_iterations;
    o.seconds = config.search_seconds * static_cast<double>(rows.instances * rows.augmentations) / static_cast<double>(config.aug);
    o.learning_rate = config.search_lr;
    o.imitation_weight = config.search_lambda;
    for (int64_t a = 0; a < rows.augmentations; ++a) {
      for (int64_t i = 0; i < rows.instances; ++i) {
        o.row_seeds.push_back(search::row_seed(static_cast<uint64_t>(config.seed), rows.first_instance + i, rows.first_augmentation + a));
      }
    }
    return o;
  };
  switch (config.search) {
    case SearchMethod::Sgbs: return search::sgbs(model, input, sgbs, options);
    case SearchMethod::EasEmb:
    case SearchMethod::EasLay: {
      search::EasOptions o;
      o.parameters = config.search == SearchMethod::EasEmb ? search::EasParameters::Embeddings : search::EasParameters::Layer;
      return search::eas(model, input, eas_options(o), options);
    }
    case SearchMethod::SgbsEas: {
      search::SgbsEasOptions o = search::published_sgbs_eas_options();
      o.eas = eas_options(o.eas);
      o.sgbs = sgbs;
      return search::sgbs_eas(model, input, o, options);
    }
    case SearchMethod::None: break;
  }
  throw Error("run_search: no search method set");
}

/// eval.improve: the classical solver from each instance's best tour, on every rank's block of
/// the instances (the sum gives every rank all of them).
at::Tensor improved_costs(const LoadedDataset& data, const EvalConfig& config, const at::Tensor& best_tour,
                          const at::Tensor& best_aug, int64_t total, Communicator* communicator) {
  const auto improve_start = std::chrono::steady_clock::now();
  const int64_t longest = best_tour.size(2);
  std::vector<std::vector<int>> tours;
  for (int64_t i = 0; i < total; ++i) {
    const auto row = best_tour[best_aug[i].item<int64_t>()][i].contiguous();
    tours.push_back(tour_of(row.data_ptr<int64_t>(), longest));
  }
  const int improve_world = communicator ? communicator->world() : 1;
  const int improve_rank = communicator ? communicator->rank() : 0;
  at::Tensor improved = improve_tours(data, config, tours, improve_world, improve_rank);
  if (improve_world > 1) improved = communicator->sum_tensor(improved);
  spdlog::info("improved {} tours with the classical solver in {:.1f}s", total,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - improve_start).count());
  return improved;
}

/// One score per instance: the best over the transforms, the identity's, the improved one, the
/// reference and whether the env refused it.
std::vector<InstanceScore> scores_of(const LoadedDataset& data, const at::Tensor& best, const at::Tensor& identity,
                                     const at::Tensor& improved, const at::Tensor& greedy, int64_t total) {
  std::vector<InstanceScore> scores;
  scores.reserve(static_cast<std::size_t>(total));
  for (int64_t i = 0; i < total; ++i) {
    InstanceScore s;
    s.index = data.first_index + i;
    s.obj = best[i].item<double>() * data.cost_scale;
    // Never worse than the decoded tour (whose cost was taken under its best transform).
    if (improved.defined()) s.obj_improved = std::min(s.obj, improved[i].item<double>() * data.cost_scale);
    s.obj_noaug = identity.data_ptr<double>()[i] * data.cost_scale;
    if (greedy.defined()) s.obj_greedy = greedy[i].item<double>() * data.cost_scale;
    if (data.references) s.ref = usable_reference(data.references->costs[static_cast<std::size_t>(i)]);
    if (!data.reference_refused.empty()) {
      s.ref_checked = true;
      s.ref_refused = data.reference_refused[static_cast<std::size_t>(i)] != 0;
    }
    scores.push_back(s);
  }
  return scores;
}

/// The progress line's mean gap: an instance counts once every augmentation group of it is done.
class RunningGap {
 public:
  RunningGap(const LoadedDataset& data, int64_t groups)
      : data_(data), groups_(groups), best_(static_cast<std::size_t>(data.instances.batch()), INFINITY),
        done_(static_cast<std::size_t>(data.instances.batch()), 0) {}

  /// `rows` [augmentations of the group, instances from `begin`]: a finished task's best costs.
  void task_done(const at::Tensor& rows, int64_t begin) {
    const auto best = std::get<0>(rows.min(0)).contiguous();
    for (int64_t k = 0; k < best.size(0); ++k) {
      const auto i = static_cast<std::size_t>(begin + k);
      best_[i] = std::min(best_[i], best.data_ptr<double>()[k]);
      if (++done_[i] < groups_ || !data_.references) continue;
      if (const auto ref = usable_reference(data_.references->costs[i])) {
        gap_sum_ += gap_pct(best_[i] * data_.cost_scale, *ref);
        ++gaps_;
      }
    }
  }
  double mean_gap() const { return gaps_ > 0 ? gap_sum_ / static_cast<double>(gaps_) : NAN; }

 private:
  const LoadedDataset& data_;
  int64_t groups_;
  std::vector<double> best_;
  std::vector<int64_t> done_;
  double gap_sum_ = 0.0;
  int64_t gaps_ = 0;
};

/// The decoding's result tables, [augmentation, instance] over all instances: every task
/// writes its own block.
struct ResultTables {
  at::Tensor best_row;    ///< the best tour's cost over the POMO starts (the searched one with a search)
  at::Tensor greedy_row;  ///< with a search: the plain greedy decoding's best_row
  at::Tensor best_tour;   ///< with eval.improve: [aug, total, longest] that tour's actions, zero-padded
  int64_t longest = 0;

  ResultTables(const TaskPlan& p, const EvalConfig& config, int64_t n) {
    // Zero where another rank decodes: the ranks' tables are then summed, which is exact.
    best_row = torch::zeros({p.aug, p.total}, torch::kDouble);
    if (config.searching()) greedy_row = torch::zeros({p.aug, p.total}, torch::kDouble);
    longest = config.improving() ? 2 * (n + 1) + 4 : 0;
    if (config.improving()) best_tour = torch::zeros({p.aug, p.total, longest}, torch::kLong);
  }
};

/// Which block a task decodes: augmentation group g of instances [begin, begin + b).
struct TaskBlock {
  int64_t g = 0, begin = 0, b = 0;

  TaskBlock(const TaskPlan& p, int64_t task) : g(task % p.groups), begin(task / p.groups * p.chunk) {
    b = std::min(p.total, begin + p.chunk) - begin;
  }
  at::Tensor of(const at::Tensor& table, const TaskPlan& p) const {
    return table.slice(0, g * p.per_group, (g + 1) * p.per_group).slice(1, begin, begin + b);
  }
};

/// What a task took: decoder steps (calls, with a search) and, with EAS, its iterations.
struct TaskEffort {
  int64_t steps = 0, iterations = 0;
};

/// One task: the rows of augmentation group g of instances [begin, end), decoded (or searched)
/// into the tables' block. `first_index`: the file index of instance 0 of `all`.
TaskEffort decode_task(model::RoutingModelImpl& m, const Instance& all, int64_t first_index, const EvalConfig& config,
                       const TaskPlan& p, const Decoders& d, int worker, int64_t task, ResultTables& tables) {
  const TaskBlock t(p, task);
  const int64_t g = t.g, b = t.b;
  const Instance part = all.slice(t.begin, t.begin + b);
  // augment8 lays its rows out augmentation-major: rows [a b, (a + 1) b) are augmentation a.
  Instance input = p.aug == 8 ? augment8(part) : part;
  if (p.groups > 1) input = input.slice(g * p.per_group * b, (g + 1) * p.per_group * b);
  model::RolloutOptions run_options = d.options[static_cast<std::size_t>(worker)];
  if (p.sampling) {
    run_options.decode = model::Decode::Sample;
    run_options.temperature = config.temperature;
    if (p.independent) run_options.gen = task_generator(config.seed, task);
  }
  auto block = [&](const at::Tensor& table) { return t.of(table, p); };
  const auto rows = block(tables.best_row);
  const auto tours = tables.best_tour.defined() ? block(tables.best_tour) : at::Tensor();
  if (config.searching()) {
    const search::SearchOutcome found =
        run_search(m, input, config, run_options, {first_index + t.begin, b, g * p.per_group, p.per_group});
    rows.copy_(found.cost.to(torch::kDouble).view({p.per_group, b}));
    block(tables.greedy_row).copy_(found.greedy_cost.to(torch::kDouble).view({p.per_group, b}));
    if (tours.defined()) tours.copy_(found.actions.view({p.per_group, b, tables.longest}));
    return {found.decoder_calls, found.iterations};
  }
  const int64_t rounds = p.sampling ? config.samples : 1;
  const BestOfRounds best = best_of_rounds(
      [&] {
        return p.shard_workers > 1 ? light_rollout_in_shards(d.shard_models, input, run_options)
                                   : model::rollout(m, input, run_options);
      },
      rounds, tables.longest);
  rows.copy_(best.cost.to(torch::kDouble).view({p.per_group, b}));
  if (tours.defined()) tours.copy_(best.actions.view({p.per_group, b, tables.longest}));
  return {best.steps, 0};
}

}  // namespace

DatasetResult evaluate(model::RoutingModelImpl& model, const LoadedDataset& data, const EvalConfig& config,
                       const EvalProgress& progress, Communicator* communicator) {
  model.eval();
  const auto start = std::chrono::steady_clock::now();
  const Instance& all = data.instances;
  const TaskPlan p = plan_tasks(model, all, config, communicator);
  Decoders d = make_decoders(model, p, data, config);
  ResultTables tables(p, config, all.size());
  std::vector<TaskEffort> effort(static_cast<std::size_t>(p.tasks));
  std::mutex progress_mutex;
  int64_t rows_done = 0;
  RunningGap running(data, p.groups);
  run_tasks(static_cast<int64_t>(p.mine.size()), p.workers, [&](int64_t k, int worker) {
    const int64_t task = p.mine[static_cast<std::size_t>(k)];
    std::optional<torch::InferenceMode> inference;  // thread-local; EAS trains, so it needs autograd
    if (!config.search_trains()) inference.emplace();
    model::RoutingModelImpl& m = worker == 0 ? model : *d.replicas[static_cast<std::size_t>(worker)];
    effort[static_cast<std::size_t>(task)] = decode_task(m, all, data.first_index, config, p, d, worker, task, tables);
    if (progress) {
      const TaskBlock t(p, task);
      const std::lock_guard<std::mutex> lock(progress_mutex);
      rows_done += p.per_group * t.b;
      running.task_done(t.of(tables.best_row, p), t.begin);
      progress(rows_done / p.aug, p.total, running.mean_gap());
    }
  });

  DatasetResult result;
  double iteration_rows = 0;  // iterations x rows, summed over this rank's tasks (the others' are 0)
  for (int64_t task = 0; task < p.tasks; ++task) {
    const TaskEffort& e = effort[static_cast<std::size_t>(task)];
    result.decode_steps += e.steps;
    iteration_rows += static_cast<double>(e.iterations * TaskBlock(p, task).b * p.per_group);
  }
  if (p.world > 1) {
    iteration_rows = communicator->sum({iteration_rows}).front();
    tables.best_row = communicator->sum_tensor(tables.best_row);
    if (tables.greedy_row.defined()) tables.greedy_row = communicator->sum_tensor(tables.greedy_row);
    if (tables.best_tour.defined()) tables.best_tour = communicator->sum_tensor(tables.best_tour);
    result.decode_steps = static_cast<int64_t>(communicator->sum({static_cast<double>(result.decode_steps)}).front());
  }
  const auto [best, best_aug] = tables.best_row.min(0);
  const auto identity = tables.best_row[0].contiguous();
  // The decoding time; the local search's is logged on its own.
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  at::Tensor improved;
  if (config.improving()) improved = improved_costs(data, config, tables.best_tour, best_aug, p.total, communicator);
  at::Tensor greedy;
  if (tables.greedy_row.defined()) greedy = std::get<0>(tables.greedy_row.min(0));
  result.scores = scores_of(data, best, identity, improved, greedy, p.total);
  if (config.search_trains()) result.search_iterations = iteration_rows / static_cast<double>(p.total * p.aug);
  result.rollouts = p.tasks;
  result.workers = p.shard_workers > 1 ? p.shard_workers
                                       : static_cast<int>(std::min<int64_t>(p.workers, static_cast<int64_t>(p.mine.size())));
  return result;
}

}  // namespace nco::train
