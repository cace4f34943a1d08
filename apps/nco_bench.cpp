// nco-bench: throughput benchmarks (not timed tests). Modes:
//   mm       the machine's matrix-product rate (the ceiling every other figure is a fraction of)
//   env      environment step throughput under a random feasible policy (POMO rollouts)
//   train    REINFORCE steps of backbone x strategy workloads, one JSON line each
//   eval     x8 greedy evaluation workloads, one JSON line each
//   kernels  the decoder's fused kernels alone at a glimpse's shapes, every instruction set, one thread
//   compare  BEFORE.jsonl AFTER.jsonl: the before/after table of two saved runs
// train/eval with --compare BEFORE.jsonl also print the table against the fresh lines.
#include <torch/types.h>
#include <torch/utils.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include "apps/app_common.h"
#include "config/run_config.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/json_line.h"
#include "core/memory.h"
#include "envs/env.h"
#include "envs/generator.h"
#include "models/model.h"
#include "bench/kernel_bench.h"
#include "bench/op_categories.h"
#include "bench/workloads.h"
#include "runtime/thread_layout.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_gib() { return nco::peak_rss_bytes() / (1024.0 * 1024.0 * 1024.0); }

void bench_env(nco::Protocol protocol, const nco::Variant& variant, int64_t size, int64_t batch, int repeats, uint64_t seed) {
  torch::InferenceMode inference;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  double step_seconds = 0, total_seconds = 0;
  int64_t steps = 0, trajectories = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto instance = nco::generate({protocol, size, 0}, variant, batch, gen);
    const auto start = Clock::now();
    nco::Env env(instance);
    env.step(env.start_nodes());
    while (!env.done()) {
      const auto weights = env.feasible().to(torch::kFloat32).view({env.batch() * env.pomo(), env.nodes()});
      const auto action = torch::multinomial(weights, 1, false, gen).view({env.batch(), env.pomo()});
      const auto t = Clock::now();
      env.step(action);
      step_seconds += seconds_since(t);
      ++steps;
    }
    (void)env.cost();
    total_seconds += seconds_since(start);
    trajectories += env.batch() * env.pomo();
  }
  std::printf("env %s %s N=%ld batch %ld: %.3f ms per step (%ld steps), %.1f instances/s with the random policy, "
              "%.0f trajectories/s; peak RSS %.2f GiB\n",
              nco::protocol_name(protocol).c_str(), variant.name().c_str(), size, batch, 1e3 * step_seconds / steps, steps,
              batch * repeats / total_seconds, trajectories / total_seconds, peak_rss_gib());
}

std::vector<nco::JsonObject> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw nco::DataError("cannot read benchmark results " + path);
  std::vector<nco::JsonObject> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto object = nco::parse_json_line(line, path + ":" + std::to_string(number));
    if (nco::json_string(object, "workload").empty()) {
      throw nco::DataError(path + ":" + std::to_string(number) + ": no \"workload\" key (not an nco-bench train/eval line)");
    }
    out.push_back(std::move(object));
  }
  return out;
}

// The time per unit of a line: seconds per optimizer step (train) or per instance (eval).
double unit_seconds(const nco::JsonObject& o) {
  return nco::json_string(o, "mode") == "train" ? nco::json_number(o, "s_per_step", 0) : nco::json_number(o, "s_per_instance", 0);
}

// A markdown table of the workloads both files have: times, speed-up (before / after), memory.
void print_comparison(const std::vector<nco::JsonObject>& before, const std::vector<nco::JsonObject>& after) {
  std::map<std::string, const nco::JsonObject*> by_key;
  for (const auto& o : before) by_key[nco::json_string(o, "workload")] = &o;
  std::printf("| workload | before s | after s | speed-up | peak RSS before GiB | after GiB | fraction of mm after |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  int matched = 0;
  for (const auto& a : after) {
    const auto it = by_key.find(nco::json_string(a, "workload"));
    if (it == by_key.end()) continue;
    const auto& b = *it->second;
    const double tb = unit_seconds(b), ta = unit_seconds(a);
    // A line measured with --no-flops has no fraction: a dash, not 0 %.
    const double fraction = nco::json_number(a, "fraction_of_mm", -1);
    char fraction_cell[32] = "—";
    if (fraction >= 0) std::snprintf(fraction_cell, sizeof fraction_cell, "%.1f %%", 100.0 * fraction);
    std::printf("| %s | %.4g | %.4g | %.2fx | %.2f | %.2f | %s |\n", nco::json_string(a, "workload").c_str(), tb, ta,
                ta > 0 ? tb / ta : 0.0, nco::json_number(b, "peak_rss_gib", 0), nco::json_number(a, "peak_rss_gib", 0),
                fraction_cell);
    ++matched;
  }
  if (matched == 0) std::printf("(no workload in common)\n");
}

std::vector<std::string> expand(const std::vector<std::string>& values, const std::vector<std::string>& all) {
  if (values.size() == 1 && values.front() == "all") return all;
  return values;
}

struct Args {
  std::string mode = "env", protocol = "mvmoe", out_path, compare_path;
  std::vector<std::string> backbones, strategies, files;
  std::vector<int64_t> sizes{50};
  int64_t batch = -1;
  int intra_op = 1;
  bool no_flops = false;
  /// Every workload's settings but its backbone, strategy, size and batch.
  nco::train::BenchWorkload workload;
};

void add_options(CLI::App& cli, Args& a) {
  const std::string default_backbone = nco::model::default_backbone().name;
  const std::string original_strategy = nco::model::QueryStrategy::original().name();
  a.backbones = {default_backbone};
  a.strategies = {original_strategy};
  nco::train::BenchWorkload& w = a.workload;
  cli.add_option("mode", a.mode, "mm, env, train, eval, kernels or compare")
      ->check(CLI::IsMember({"mm", "env", "train", "eval", "kernels", "compare"}))
      ->required();
  cli.add_option("files", a.files, "compare: BEFORE.jsonl AFTER.jsonl")->expected(0, 2);
  cli.add_option("--backbone", a.backbones, "train/eval: backbones (" + nco::join(nco::model::backbone_names(), ", ") + "), or 'all'")
      ->default_str(default_backbone);
  cli.add_option("--strategy", a.strategies,
                 "train/eval: query strategies (" + nco::join(nco::model::QueryStrategy::preset_names(), ", ") +
                     "), or 'all' for " + nco::join(nco::model::compared_strategy_names(), ", "))
      ->default_str(original_strategy);
  cli.add_option("--size", a.sizes,
                 "customers N (repeatable; env uses the first; kernels: N query rows over N + 1 nodes)")
      ->default_str("50");
  cli.add_option("--batch", a.batch,
                 "instances per step (train, default 64; env, default 64) or per chunk (eval, default nco-eval's)");
  cli.add_option("--instances", w.instances, "eval: instances decoded")->default_val(40);
  cli.add_option("--aug", w.aug, "eval: 1 or 8 augmentations")->default_val(8)->check(CLI::IsMember({1, 8}));
  cli.add_option("--repeats", w.repeats,
                 "mm: best of; env: batches; train: timed steps after 1 warm-up; kernels: best of rounds of 0.2 s")
      ->default_val(3);
  cli.add_option("--seed", w.seed, "random seed (weights, instances, sampling)")->default_val(1234);
  cli.add_option("--variant", w.variant, "the variant of generated instances")->default_val("CVRP");
  cli.add_option("--protocol", a.protocol, "env: mvmoe or routefinder")->default_val("mvmoe");
  cli.add_option("--checkpoint", w.checkpoint, "eval: weights to load instead of a random init (nco model file)");
  cli.add_option("--from", w.from, "eval: 'official' if --checkpoint is an official checkpoint of --backbone")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--data", w.data, "eval: instance file to decode instead of generated instances (its first --instances)");
  nco::app::add_list_keys_option(cli, nco::run_config_schema());
  cli.add_option("--set", w.overrides, "train/eval: key=value on every workload's configuration (e.g. model.encoder_layers=2)");
  cli.add_flag("--no-flops", a.no_flops, "train/eval: skip the FLOP-counting pass (halves the time; no fraction of mm)");
  cli.add_option("--best-of", w.best_of,
                 "train/eval: time the workload this many times and report the fastest pass (on a shared machine "
                 "noise only adds time)")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
  cli.add_option("--profile-ops", w.profile_ops,
                 "train/eval: one more pass timing every tensor operator of the timed work; print the top K by self time, "
                 "then the time by category (" + nco::join(std::vector<std::string>(nco::train::kOpCategories.begin(), nco::train::kOpCategories.end()), ", ") +
                 ", outside every operator) as shares of the worker time, to stderr; the shares also go on the JSON line (share_*)");
  cli.add_option("--out", a.out_path, "train/eval/kernels: also write the JSON lines to FILE (atomically)");
  cli.add_option("--compare", a.compare_path, "train/eval: print the before/after table against this saved JSON Lines file");
  cli.add_option("--threads", w.threads,
                 "mm/env: intra-op threads; train/eval: cores, i.e. workers running shards or chunks (sets train.threads / "
                 "eval.threads); 0 = every core")
      ->default_val(0);
  cli.add_option("--intra-op", a.intra_op,
                 "train/eval: intra-op threads of every kernel (nco uses 1: measured faster on the decoding loop's small "
                 "operations; more only to measure that)")
      ->default_val(1);
}

/// train / eval: one JSON line per workload of --backbone x --strategy x --size, against the
/// machine's matrix-product rate with every core.
void run_workloads(const Args& a) {
  const auto before = a.compare_path.empty() ? std::vector<nco::JsonObject>{} : read_lines(a.compare_path);
  at::set_num_threads(nco::train::worker_count(0));
  nco::train::set_blas_threads(nco::train::worker_count(0));
  const double mm = nco::train::measure_mm_gflops(5);
  nco::train::use_single_threaded_kernels();
  at::set_num_threads(a.intra_op);
  std::vector<nco::JsonObject> fresh;
  std::string lines;
  for (const auto& backbone : expand(a.backbones, nco::model::backbone_names())) {
    for (const auto& strategy : expand(a.strategies, nco::model::compared_strategy_names())) {
      for (const auto size : a.sizes) {
        nco::train::BenchWorkload w = a.workload;
        w.mode = a.mode;
        w.backbone = backbone;
        w.strategy = strategy;
        w.size = size;
        w.batch = a.batch >= 0 ? a.batch : (a.mode == "train" ? 64 : 0);
        w.count_flops = !a.no_flops;
        std::fprintf(stderr, "%s ...\n", w.key().c_str());
        const std::string line = nco::train::run_bench(w, mm).str();
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
        lines += line + "\n";
        fresh.push_back(nco::parse_json_line(line, "nco-bench"));
        if (!a.out_path.empty()) nco::write_file_atomic(a.out_path, lines);
      }
    }
  }
  if (!before.empty()) print_comparison(before, fresh);
}

/// kernels: one JSON line per kernel, instruction set and --size, on one thread, against the
/// one-thread matrix-product rate: the better of a reading before and one after (on a shared
/// machine noise only lowers it, and a low reading would inflate the fractions).
void run_kernels(const Args& a) {
  at::set_num_threads(1);
  const double mm_before = nco::train::measure_mm_gflops(5);
  std::vector<std::pair<nco::train::KernelBenchShape, std::vector<nco::train::KernelTiming>>> measured;
  for (const auto size : a.sizes) {
    if (size < 1) throw nco::ConfigError("nco-bench kernels: --size " + std::to_string(size) + " is below 1");
    const nco::train::KernelBenchShape shape{size, size + 1, 8};
    std::fprintf(stderr, "kernels P=%ld M=%ld ...\n", shape.rows, shape.width);
    measured.emplace_back(shape, nco::train::time_kernels(shape, static_cast<int>(a.workload.repeats), a.workload.seed));
    if (measured.back().second.empty()) {
      std::fprintf(stderr, "no instruction set here runs nco's kernels (they need AVX2 + FMA or AVX-512)\n");
    }
  }
  const double mm = std::max(mm_before, nco::train::measure_mm_gflops(5));
  std::string lines;
  for (const auto& [shape, timings] : measured) {
    for (const auto& t : timings) lines += nco::train::kernel_line(shape, t, mm).str() + "\n";
  }
  std::printf("%s", lines.c_str());
  if (!a.out_path.empty()) nco::write_file_atomic(a.out_path, lines);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-bench: throughput benchmarks, not timed tests.\n"
               "  mm       matrix-product rate (2048^3 float32), the machine's limit\n"
               "  env      environment steps under a random policy\n"
               "  train    REINFORCE steps (1 warm-up + --repeats timed), one JSON line per workload\n"
               "  eval     x8 greedy evaluation of --instances instances, one JSON line per workload\n"
               "  kernels  the decoder's fused kernels alone (glimpse forward, backward) at every instruction set\n"
               "  compare  BEFORE.jsonl AFTER.jsonl: the before/after table of two saved runs\n"
               "Workloads are the cross product of --backbone x --strategy x --size."};
  Args a;
  add_options(cli, a);
  return nco::app::run(cli, argc, argv, [&] {
    if (a.mode == "compare") {
      if (a.files.size() != 2) throw nco::ConfigError("nco-bench compare needs two files: BEFORE.jsonl AFTER.jsonl");
      print_comparison(read_lines(a.files[0]), read_lines(a.files[1]));
      return 0;
    }
    if (a.mode == "mm" || a.mode == "env") {
      nco::app::configure_threads(a.workload.threads);
    } else {
      nco::train::use_single_threaded_kernels();
      at::set_num_threads(a.intra_op);
    }
    if (a.mode == "mm") {
      std::printf("mm 2048x2048x2048: %.1f GFLOP/s (best of %d, %d threads)\n",
                  nco::train::measure_mm_gflops(static_cast<int>(a.workload.repeats)), static_cast<int>(a.workload.repeats),
                  at::get_num_threads());
      return 0;
    }
    if (a.mode == "env") {
      bench_env(nco::parse_protocol(a.protocol), nco::Variant::parse(a.workload.variant), a.sizes.front(),
                a.batch > 0 ? a.batch : 64, static_cast<int>(a.workload.repeats), a.workload.seed);
      return 0;
    }
    if (a.mode == "kernels") {
      run_kernels(a);
      return 0;
    }
    run_workloads(a);
    return 0;
  });
}
