// nco-bench: throughput benchmarks (not timed tests). Modes grow with the product:
//   mm   the machine's matrix-product rate (the ceiling every other figure is a fraction of)
//   env  environment step throughput under a random feasible policy (POMO rollouts)
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "apps/app_common.h"
#include "core/error.h"
#include "core/memory.h"
#include "envs/env.h"
#include "envs/generator.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_gib() { return nco::peak_rss_bytes() / (1024.0 * 1024.0 * 1024.0); }

void bench_mm(int repeats) {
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
  std::printf("mm %ldx%ldx%ld: %.1f GFLOP/s (best of %d)\n", n, n, n, 2.0 * n * n * n / best / 1e9, repeats);
}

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-bench: throughput benchmarks. Modes: mm (matrix-product rate), env (environment steps)."};
  std::string mode = "env", protocol = "mvmoe", variant = "CVRP";
  int64_t size = 100, batch = 64, seed = 1;
  int repeats = 3, threads = 0;
  cli.add_option("mode", mode, "what to measure: mm or env")->check(CLI::IsMember({"mm", "env"}));
  cli.add_option("--protocol", protocol, "env: mvmoe or routefinder")->default_val("mvmoe");
  cli.add_option("--variant", variant, "env: variant name")->default_val("CVRP");
  cli.add_option("--size", size, "env: customers N")->default_val(100);
  cli.add_option("--batch", batch, "env: instances per batch")->default_val(64);
  cli.add_option("--repeats", repeats, "repetitions (mm: best of; env: batches)")->default_val(3);
  cli.add_option("--seed", seed, "random seed")->default_val(1);
  nco::app::add_threads_option(cli, threads);
  return nco::app::run(cli, argc, argv, [&] {
    nco::app::configure_threads(threads);
    std::printf("threads: %d\n", at::get_num_threads());
    if (mode == "mm") {
      bench_mm(repeats);
    } else {
      bench_env(nco::parse_protocol(protocol), nco::Variant::parse(variant), size, batch, repeats, static_cast<uint64_t>(seed));
    }
    return 0;
  });
}
