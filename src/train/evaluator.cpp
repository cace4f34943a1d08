#include "train/evaluator.h"

#include <torch/torch.h>

#include <chrono>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "envs/benchmark_files.h"
#include "envs/dataset.h"
#include "envs/generator.h"
#include "models/policy.h"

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
                       const EvalProgress& progress) {
  torch::InferenceMode inference;
  model.eval();
  const auto start = std::chrono::steady_clock::now();
  const Instance& all = data.instances;
  const int64_t total = all.batch();
  const int64_t chunk = config.chunk_instances(all.size());

  model::RolloutOptions options;
  options.env.pomo_size = config.pomo_size;
  options.env.cost_rounding_scale = data.cost_rounding_scale;
  options.gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config.seed));

  DatasetResult result;
  result.scores.reserve(static_cast<std::size_t>(total));
  for (int64_t begin = 0; begin < total; begin += chunk) {
    const int64_t end = std::min(total, begin + chunk), b = end - begin;
    const Instance part = all.slice(begin, end);
    const Instance input = config.aug == 8 ? augment8(part) : part;
    const auto best_per_row = std::get<0>(model::rollout(model, input, options).cost.min(1));  // [aug * b]
    const auto per_aug = best_per_row.view({config.aug, b}).to(torch::kDouble);
    const auto best = std::get<0>(per_aug.min(0)).contiguous();
    const auto identity = per_aug[0].contiguous();
    for (int64_t i = 0; i < b; ++i) {
      InstanceScore s;
      s.index = data.first_index + begin + i;
      s.obj = best.data_ptr<double>()[i] * data.cost_scale;
      s.obj_noaug = identity.data_ptr<double>()[i] * data.cost_scale;
      if (data.references) s.ref = usable_reference(data.references->costs[static_cast<std::size_t>(begin + i)]);
      result.scores.push_back(s);
    }
    if (progress) progress(end, total);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace nco::train
