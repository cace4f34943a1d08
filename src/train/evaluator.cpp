#include "train/evaluator.h"

#include <torch/torch.h>

#include <chrono>
#include <mutex>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "envs/benchmark_files.h"
#include "envs/dataset.h"
#include "envs/generator.h"
#include "models/policy.h"
#include "train/distributed.h"
#include "train/thread_layout.h"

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
  RawDataset raw;
  BenchmarkSet bench;
  if (ends_with(spec.data, ".pkl") || ends_with(spec.data, ".npz")) {
    LoadOptions o;
    o.protocol = protocol;
    if (ends_with(spec.data, ".pkl")) o.variant = spec.variant;
    raw.instances = load_instances(spec.data, o);
    if (!reference.empty()) raw.references = load_solutions(reference);
    return raw;
  }
  if (ends_with(spec.data, ".vrp")) {
    bench = read_cvrplib(spec.data, reference, protocol);
  } else if (ends_with(spec.data, ".txt")) {
    const bool lkh = is_lkh_text(spec.data);
    if (lkh && !reference.empty()) {
      throw ConfigError(spec.reference + ": " + spec.data + " carries its own LKH tours; give no --reference for it");
    }
    bench = lkh ? read_lkh_text(spec.data, protocol) : read_solomon(spec.data, reference, protocol);
  } else {
    throw DataError(spec.data + ": unknown dataset format (expected .pkl, .npz, .vrp, or .txt: Solomon or ReLD's LKH sets)");
  }
  raw.instances = std::move(bench.instances);
  raw.references = std::move(bench.references);
  raw.cost_scale = bench.cost_scale;
  raw.cost_rounding_scale = bench.cost_rounding_scale;
  return raw;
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
  return out;
}

DatasetResult evaluate(model::RoutingModelImpl& model, const LoadedDataset& data, const EvalConfig& config,
                       const EvalProgress& progress, Communicator* communicator) {
  model.eval();
  const auto start = std::chrono::steady_clock::now();
  const Instance& all = data.instances;
  const int64_t total = all.batch(), aug = config.aug;

  // The work is cut into tasks of (a chunk of instances, a group of their augmentations), run on
  // single-threaded workers with one model replica each. An augmented instance is decoded on its
  // own, whatever else its batch holds, so the cut changes no result; tasks are made small enough
  // to give every worker one. A model that couples a batch (MVMoE-L's draws) decodes whole chunks
  // in order from one generator instead.
  const bool independent = model::eval_chunks_independent(model.config());
  const int workers = independent ? worker_count(config.threads) : 1;
  // Ranks of a sharded evaluation: each takes every world-th task.
  const int world = independent && communicator ? communicator->world() : 1;
  const int rank = world > 1 ? communicator->rank() : 0;
  int64_t chunk = config.chunk_instances(all.size());
  int64_t groups = 1;  // augmentation groups per chunk: 1, 2, 4 or 8
  if (independent) {
    // Cache-sized tasks (measured 1.5x faster than memory-sized chunks at N = 50), enough of them
    // for every worker; an instance too large for one task has its augmentations split.
    const int64_t per_instance = config.instance_elements(all.size());
    chunk = std::min(chunk, std::max<int64_t>(1, config.task_elements / per_instance));
    if (workers * world > 1) chunk = std::min(chunk, (total + workers * world - 1) / (workers * world));
    while (groups < aug && per_instance / groups > config.task_elements) groups *= 2;
  }
  const int64_t chunks = (total + chunk - 1) / chunk;
  while (independent && chunks * groups < workers * world && groups < aug) groups *= 2;
  const int64_t per_group = aug / groups, tasks = chunks * groups;
  std::vector<int64_t> mine;  // this rank's tasks
  for (int64_t t = rank; t < tasks; t += world) mine.push_back(t);

  const auto used = static_cast<std::size_t>(std::max<int64_t>(1, std::min<int64_t>(workers, static_cast<int64_t>(mine.size()))));
  std::vector<std::shared_ptr<model::RoutingModelImpl>> replicas(used);
  for (std::size_t w = 1; w < used; ++w) replicas[w] = model::replicate(model);
  std::vector<model::RolloutOptions> options(used);
  for (auto& o : options) {
    o.env.pomo_size = config.pomo_size;
    o.env.cost_rounding_scale = data.cost_rounding_scale;
    o.gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config.seed));
  }

  // best_row[a][i]: the best tour over the POMO starts of instance i under augmentation a (zero
  // where another rank decodes: the ranks' rows are then summed, which is exact).
  auto best_row = torch::zeros({aug, total}, torch::kDouble);
  std::vector<int64_t> steps(static_cast<std::size_t>(tasks), 0);
  std::mutex progress_mutex;
  int64_t rows_done = 0;
  run_tasks(static_cast<int64_t>(mine.size()), workers, [&](int64_t k, int worker) {
    const int64_t task = mine[static_cast<std::size_t>(k)];
    torch::InferenceMode inference;  // thread-local
    model::RoutingModelImpl& m = worker == 0 ? model : *replicas[static_cast<std::size_t>(worker)];
    const int64_t c = task / groups, g = task % groups;
    const int64_t begin = c * chunk, end = std::min(total, begin + chunk), b = end - begin;
    const Instance part = all.slice(begin, end);
    // augment8 lays its rows out augmentation-major: rows [a b, (a + 1) b) are augmentation a.
    Instance input = aug == 8 ? augment8(part) : part;
    if (groups > 1) input = input.slice(g * per_group * b, (g + 1) * per_group * b);
    const model::Rollout r = model::rollout(m, input, options[static_cast<std::size_t>(worker)]);
    steps[static_cast<std::size_t>(task)] = r.steps;
    const auto best = std::get<0>(r.cost.min(1)).to(torch::kDouble).view({per_group, b});
    best_row.slice(0, g * per_group, (g + 1) * per_group).slice(1, begin, end).copy_(best);
    if (progress) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      rows_done += per_group * b;
      progress(rows_done / aug, total);
    }
  });

  DatasetResult result;
  for (const auto s : steps) result.decode_steps += s;  // this rank's tasks (the others' are 0)
  if (world > 1) {
    best_row = communicator->sum_tensor(best_row);
    result.decode_steps = static_cast<int64_t>(communicator->sum({static_cast<double>(result.decode_steps)}).front());
  }
  const auto best = std::get<0>(best_row.min(0)).contiguous();
  const auto identity = best_row[0].contiguous();
  result.scores.reserve(static_cast<std::size_t>(total));
  for (int64_t i = 0; i < total; ++i) {
    InstanceScore s;
    s.index = data.first_index + i;
    s.obj = best.data_ptr<double>()[i] * data.cost_scale;
    s.obj_noaug = identity.data_ptr<double>()[i] * data.cost_scale;
    if (data.references) s.ref = usable_reference(data.references->costs[static_cast<std::size_t>(i)]);
    result.scores.push_back(s);
  }
  result.rollouts = tasks;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace nco::train
