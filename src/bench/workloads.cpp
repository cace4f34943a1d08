#include "bench/workloads.h"

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/optim/adamw.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "core/config.h"
#include "core/error.h"
#include "core/memory.h"
#include "problem/env_config.h"
#include "models/checkpoint.h"
#include "models/fast_decoder.h"
#include "models/glimpse.h"
#include "models/mixture_pointer.h"
#include "catalog/model_config.h"
#include "bench/flop_counter.h"
#include "bench/op_categories.h"
#include "bench/op_profiler.h"
#include "config/eval_config.h"
#include "eval/evaluator.h"
#include "config/run_config.h"
#include "config/train_config.h"
#include "runtime/thread_layout.h"
#include "train/train_step.h"

namespace nco::train {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
constexpr int64_t kLargeCapacity = 50;

double gib(double bytes) { return bytes / (1024.0 * 1024.0 * 1024.0); }

// The workload's run configuration: the backbone's home protocol with its training recipe
// (RouteFinder: AdamW, reward normalisation, clipping), one variant, then the user's overrides.
Config workload_config(const BenchWorkload& w) {
  Config c(run_config_schema());
  const Protocol protocol = model::backbone_info(w.backbone).home;
  c.apply_override("env.protocol=" + protocol_name(protocol));
  // The MVMoE generator defines capacities up to N = 200; larger sets take the capacity of the
  // 'large' evaluation suite (50), set before the size so that the size is accepted.
  if (protocol == Protocol::Mvmoe && w.size > 200) c.apply_override("env.capacity=" + std::to_string(kLargeCapacity));
  c.apply_override("env.size=" + std::to_string(w.size));
  c.apply_override("env.variants=[" + w.variant + "]");
  c.apply_override("model.backbone=" + w.backbone);
  c.apply_override("model.strategy=" + w.strategy);
  c.apply_override("train.batch_size=" + std::to_string(w.batch));
  c.apply_override("seed=" + std::to_string(w.seed));
  c.apply_override("train.threads=" + std::to_string(w.threads));
  if (protocol == Protocol::RouteFinder) {
    c.apply_override("train.optimizer=adamw");
    c.apply_override("train.lr=3e-4");
    c.apply_override("train.reward_normalization=exponential");
    c.apply_override("train.grad_clip=1.0");
  }
  for (const auto& o : w.overrides) c.apply_override(o);
  return c;
}

struct Measured {
  double seconds = 0;       ///< timed work
  int64_t units = 0;        ///< timed optimizer steps (train) or instances (eval)
  int64_t instances = 0;    ///< instances in the timed work
  int64_t decode_steps = 0; ///< decoding steps of the timed work
  int64_t rollouts = 0;     ///< rollouts of the timed work (train: one per step; eval: one per chunk)
  int64_t parameters = 0;
  double flops = 0;         ///< matrix-product FLOPs of the timed work (passes with a counter)
  int64_t shards = 1;       ///< train: batch shards
  int64_t workers = 1;      ///< worker threads the work ran on
  std::vector<OpTime> ops;  ///< the operators of the timed work (passes with a profiler)
};

// What a pass may observe besides its time: matrix-product FLOPs, or operator times.
struct Probes {
  const FlopCounter* counter = nullptr;
  const OpProfiler* profiler = nullptr;
};

// The train workload; the probes read the timed steps only.
Measured train_pass(const BenchWorkload& w, const Config& config, const Probes& probes) {
  const FlopCounter* counter = probes.counter;
  const EnvConfig env = read_env_config(config);
  const auto model_config = model::read_model_config(config, env.protocol, env.variants);
  const TrainConfig train = read_train_config(config, env.protocol);
  torch::manual_seed(w.seed);
  auto model = model::build_model(model_config);
  auto optimizer = make_optimizer(train, *model);
  auto normalizer = make_reward_normalizer(train);
  ReinforceStep reinforce(*model, training_shards(train, model_config), worker_count(train.threads));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(w.seed);
  Measured m;
  m.parameters = model::parameter_count(*model);
  m.shards = reinforce.shards();
  m.workers = std::min<int64_t>(m.shards, worker_count(train.threads));
  for (int64_t step = 0; step < 1 + w.repeats; ++step) {
    const TrainingBatch batch = draw_training_batch(env, train, w.batch, gen);
    const double flops_before = counter ? counter->flops() : 0.0;
    const std::vector<OpTime> ops_before = probes.profiler ? probes.profiler->table() : std::vector<OpTime>{};
    const auto start = Clock::now();
    const StepStats s = reinforce.run(*optimizer, normalizer.get(), train, env, batch.instances, gen);
    if (step == 0) continue;  // warm-up: first-touch allocations, lazy initialisation
    m.seconds += seconds_since(start);
    if (counter) m.flops += counter->flops() - flops_before;
    if (probes.profiler) m.ops = combine_profiles(m.ops, combine_profiles(probes.profiler->table(), ops_before, -1), +1);
    m.units += 1;
    m.instances += w.batch;
    m.decode_steps += s.decode_steps;
    m.rollouts += 1;
  }
  return m;
}

model::LoadedModel eval_model(const BenchWorkload& w, const Config& config, const EnvConfig& env) {
  if (w.checkpoint.empty()) {
    torch::manual_seed(w.seed);
    model::LoadedModel out;
    out.config = model::read_model_config(config, env.protocol, env.variants);
    out.model = model::build_model(out.config);
    return out;
  }
  if (w.from == "official") return model::load_official(w.checkpoint, w.backbone);
  return model::load_model(w.checkpoint);
}

Measured eval_pass(const BenchWorkload& w, const Config& config, const Probes& probes) {
  const FlopCounter* counter = probes.counter;
  const EnvConfig env = read_env_config(config);
  EvalConfig eval = read_eval_config(config);
  eval.aug = w.aug;
  eval.num = w.instances;
  eval.batch_size = w.batch;
  eval.seed = static_cast<int64_t>(w.seed);
  eval.threads = w.threads;
  DatasetSpec spec;
  if (w.data.empty()) {
    spec.name = "generated";
    spec.variant = Variant::parse(w.variant);
    spec.generated_size = w.size;
    spec.generated_capacity = env.capacity;
    eval.generated_num = w.instances;
  } else {
    spec.name = spec.data = w.data;
    spec.variant = Variant::parse(w.variant);
  }
  const model::LoadedModel loaded = eval_model(w, config, env);
  const LoadedDataset data = load_dataset(spec, loaded.config.protocol, eval);
  const double flops_before = counter ? counter->flops() : 0.0;
  const std::vector<OpTime> ops_before = probes.profiler ? probes.profiler->table() : std::vector<OpTime>{};
  const DatasetResult r = evaluate(*loaded.model, data, eval);
  Measured m;
  if (counter) m.flops = counter->flops() - flops_before;
  if (probes.profiler) m.ops = combine_profiles(probes.profiler->table(), ops_before, -1);
  m.seconds = r.seconds;
  m.units = data.instances.batch();
  m.instances = m.units;
  m.decode_steps = r.decode_steps;
  m.rollouts = r.rollouts;
  m.parameters = model::parameter_count(*loaded.model);
  m.workers = r.workers;
  return m;
}

Measured run_pass(const BenchWorkload& w, const Config& config, const Probes& probes = {}) {
  return w.mode == "train" ? train_pass(w, config, probes) : eval_pass(w, config, probes);
}

// Once more, timing every operator of the timed work (the hooks' overhead makes these times
// larger than the timed pass's; their shares are what to read): the top operators to stderr,
// then the step by category (op_categories.h) as shares of the pass's worker time (wall time x
// workers), with what lies outside every operator, and the time the counted products would take
// at the mm rate. The shares also go on the JSON line.
void add_profile(JsonLine& line, const BenchWorkload& w, const Config& config, double counted_flops, double mm_gflops) {
  Measured p;
  {
    const OpProfiler profiler;
    p = run_pass(w, config, Probes{nullptr, &profiler});
  }
  double in_ops = 0;
  for (const auto& o : p.ops) in_ops += o.self_seconds;
  const double capacity = p.seconds * static_cast<double>(p.workers);
  std::fprintf(stderr, "operators by self time (%s; timed work %.2f s x %ld worker(s), %.2f s in operators):\n", w.key().c_str(),
               p.seconds, static_cast<long>(p.workers), in_ops);
  for (std::size_t i = 0; i < p.ops.size() && i < static_cast<std::size_t>(w.profile_ops); ++i) {
    std::fprintf(stderr, "  %5.1f %%  %8.3f s  %9ld calls  %s\n", 100.0 * p.ops[i].self_seconds / in_ops, p.ops[i].self_seconds,
                 static_cast<long>(p.ops[i].calls), p.ops[i].name.c_str());
  }
  std::fprintf(stderr, "by category (share of the worker time):\n");
  const std::vector<CategoryTime> categories = by_category(p.ops);  // products first
  for (const auto& c : categories) {
    std::fprintf(stderr, "  %5.1f %%  %8.3f s  %9ld calls  %s\n", 100.0 * c.self_seconds / capacity, c.self_seconds,
                 static_cast<long>(c.calls), c.category.c_str());
    line.add("share_" + c.category, c.self_seconds / capacity);
  }
  const double outside = std::max(0.0, capacity - in_ops);
  std::fprintf(stderr, "  %5.1f %%  %8.3f s  %9s        outside every operator (the autograd engine's scheduling, nco's loops, waiting)\n",
               100.0 * outside / capacity, outside, "");
  line.add("share_outside_ops", outside / capacity).add("profile_seconds", p.seconds);
  if (counted_flops > 0) {
    const double ideal = counted_flops / (mm_gflops * 1e9);
    std::fprintf(stderr, "  the counted products would take %.3f s at the mm rate (%.0f GFLOP/s, every core): %.1f %% of the "
                 "profiled pass's %.3f s wall time; in the products the workers spent %.3f s\n",
                 ideal, mm_gflops, 100.0 * ideal / p.seconds, p.seconds, categories.front().self_seconds);
  }
}

}  // namespace

std::string BenchWorkload::key() const {
  std::string k = mode + " " + backbone + " " + strategy + " N=" + std::to_string(size) + " batch=" + std::to_string(batch);
  if (mode == "eval") k += " instances=" + std::to_string(instances) + " aug=" + std::to_string(aug);
  if (!checkpoint.empty()) k += " checkpoint=" + checkpoint;
  if (!data.empty()) k += " data=" + data;
  for (const auto& o : overrides) k += " " + o;
  return k;
}

double measure_mm_gflops(int repeats) {
  torch::NoGradGuard no_grad;
  const int64_t n = 2048;
  const auto a = torch::rand({n, n}), b = torch::rand({n, n});
  auto c = torch::mm(a, b);  // warm-up
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto t = Clock::now();
    torch::mm_out(c, a, b);
    best = std::min(best, seconds_since(t));
  }
  return 2.0 * n * n * n / best / 1e9;
}

JsonLine run_bench(const BenchWorkload& w, double mm_gflops) {
  if (w.mode != "train" && w.mode != "eval") throw ConfigError("nco-bench: unknown workload mode '" + w.mode + "'");
  const Config config = workload_config(w);
  const bool peak_is_per_workload = reset_peak_rss();
  // The same deterministic work `best_of` times; the fastest pass is the figure (noise from
  // other tenants only ever adds time), the slowest is reported beside it.
  Measured m = run_pass(w, config);
  double slowest = m.seconds;
  for (int64_t pass = 1; pass < w.best_of; ++pass) {
    const Measured again = run_pass(w, config);
    slowest = std::max(slowest, again.seconds);
    if (again.seconds < m.seconds) m = again;
  }
  const double peak = peak_rss_bytes();
  if (m.units == 0 || m.seconds <= 0) throw Error("nco-bench: the workload '" + w.key() + "' timed nothing");

  JsonLine line;
  line.add("workload", w.key()).add("mode", w.mode).add("backbone", w.backbone).add("strategy", w.strategy);
  line.add("n", w.size).add("batch", w.batch).add("workers", m.workers).add("intra_op_threads", at::get_num_threads());
  if (w.mode == "train") {
    line.add("shards", m.shards)
        .add("fast_encoder", config.get_bool("train.fast_attention") && config.get_bool("train.fast_encoder") &&
                                 model::fast_attention_available())
        .add("fast_pointer", config.get_bool("train.fast_attention") && config.get_bool("train.fast_pointer") &&
                                 model::fast_attention_available());
  }
  line.add("parameters", m.parameters).add("fused_softmax", model::glimpse_uses_fused_softmax())
      .add("blocked_glimpse", model::glimpse_uses_blocked_forward())
      .add("fused_pointer", model::pointer_uses_fused_forward())
      .add("fused_mixture_pointer", model::mixture_pointer_uses_fused())
      .add("factored_decoding", config.get_bool(w.mode == "train" ? "train.factored_decoding" : "eval.factored_decoding"))
      .add("fast_attention", config.get_bool(w.mode == "train" ? "train.fast_attention" : "eval.fast_attention") &&
                                 model::fast_attention_available())
      .add("isa", model::active_isa_name());
  line.add("instances_per_s", m.instances / m.seconds);
  if (w.mode == "train") {
    line.add("s_per_step", m.seconds / static_cast<double>(m.units)).add("steps_timed", m.units);
  } else {
    line.add("s_per_instance", m.seconds / static_cast<double>(m.units)).add("instances", m.units).add("aug", w.aug);
  }
  line.add("decode_steps_per_rollout", static_cast<double>(m.decode_steps) / static_cast<double>(m.rollouts));
  line.add("seconds", m.seconds).add("passes", w.best_of).add("slowest_pass_seconds", slowest);
  line.add("peak_rss_gib", gib(peak)).add("peak_rss_scope", peak_is_per_workload ? "workload" : "process");
  double counted_flops = 0;  // of the timed work; 0: not counted
  if (w.count_flops) {
    // The same work again (the same seed gives the same decisions), counting matrix products.
    Measured counted;
    {
      const FlopCounter counter;
      counted = run_pass(w, config, Probes{&counter, nullptr});
    }
    if (counted.decode_steps != m.decode_steps) {
      throw Error("nco-bench: the counting pass took " + std::to_string(counted.decode_steps) + " decoding steps, the timed one " +
                  std::to_string(m.decode_steps) + " (the workload is not deterministic)");
    }
    counted_flops = counted.flops;
    const double gflop = counted.flops / 1e9;
    line.add("gflop_per_instance", gflop / static_cast<double>(m.instances));
    line.add("gflop_per_s", gflop / m.seconds);
    line.add("mm_gflop_per_s", mm_gflops);
    line.add("fraction_of_mm", gflop / m.seconds / mm_gflops);
  } else {
    line.add("mm_gflop_per_s", mm_gflops);
  }
  if (w.profile_ops > 0) add_profile(line, w, config, counted_flops, mm_gflops);
  return line;
}

}  // namespace nco::train
