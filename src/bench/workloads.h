// nco-bench's fixed workloads, each measured as nco-train / nco-eval run it:
//   train  REINFORCE steps (train_step.h) of a full-size backbone x strategy, random init,
//          fresh CVRP batches (their generation excluded from the time, as the official
//          measurements do), 1 warm-up step then `repeats` timed ones;
//   eval   x8 greedy evaluation (evaluator.h) of generated CVRP instances, or of a dataset file
//          with given weights.
// Each gives one JSON line: throughput, time per step / instance, decoding steps, peak RSS, the
// counted matrix-product FLOPs (a second, identical pass under a FlopCounter, checked to take the
// same decoding steps), the achieved GFLOP/s and its fraction of the machine's `mm` rate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/json_line.h"

namespace nco::train {

struct BenchWorkload {
  std::string mode = "train";      ///< train | eval
  std::string backbone;             ///< a registered backbone (nco-bench: the default one unless told)
  std::string strategy;             ///< a registered strategy preset (nco-bench: the original one unless told)
  int64_t size = 50;               ///< customers N
  int64_t batch = 64;              ///< train: instances per step; eval: instances per chunk (0: nco-eval's default)
  int64_t instances = 40;          ///< eval: instances decoded
  int64_t repeats = 3;             ///< train: timed steps after the warm-up
  int64_t aug = 8;                 ///< eval: 1 or 8
  uint64_t seed = 1234;
  std::string variant = "CVRP";
  std::string checkpoint;          ///< eval: weights (an nco model file, or official with `from`)
  std::string from;                ///< "official": `checkpoint` is an official checkpoint of `backbone`
  std::string data;                ///< eval: instance file instead of generated instances
  std::vector<std::string> overrides;  ///< key=value on the workload's configuration
  int64_t best_of = 1;             ///< timed passes; the fastest is reported (the machine may be shared and noisy)
  bool count_flops = true;
  int profile_ops = 0;             ///< > 0: a profiling pass; the top this-many operators by self time go to stderr
  int threads = 0;                 ///< cores (train.threads / eval.threads); 0: every core

  /// What identifies the workload across runs (nco-bench --compare matches on it).
  std::string key() const;
};

/// The machine's limit: GFLOP/s of a 2048^3 float32 torch::mm, best of `repeats`, with the
/// current intra-op thread count.
double measure_mm_gflops(int repeats);

/// Runs the workload; `mm_gflops` is the rate its fraction is taken of.
JsonLine run_bench(const BenchWorkload& w, double mm_gflops);

}  // namespace nco::train
