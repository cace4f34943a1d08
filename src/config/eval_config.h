// The eval.* section of a run configuration (and data.root): how nco-eval decodes and where
// the published data live.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/config.h"
#include "config/search_method.h"
#include "solver/method.h"

namespace nco::train {

struct EvalConfig {
  std::string data_root = "data";
  std::optional<std::string> suite;
  int64_t aug = 8;                       ///< 1 or 8 (the dihedral transforms)
  int64_t offset = 0, num = -1;          ///< instances [offset, offset + num) of every file (-1: to the end)
  int64_t batch_size = 0;                ///< instances per chunk; 0: from max_batch_elements
  int64_t max_batch_elements = 1 << 24;  ///< chunk bound: instances x aug x POMO x (N + 1)
  int64_t task_elements = 1 << 16;       ///< independent models: the size tasks are cut to (cache-sized)
  int64_t pomo_size = 0;                 ///< 0: the protocol's
  int64_t seed = 2024;                   ///< MVMoE-L's test-time draws, generated sets
  int64_t generated_num = 128;           ///< instances of each generated (large-scale) set
  int threads = 0;
  enum class Decode { Greedy, Sampling };
  Decode decode = Decode::Greedy;
  int64_t samples = 16;                  ///< sampling: sampled rollouts (each from every POMO start)
  double temperature = 1.0;              ///< sampling: softmax temperature
  bool factored_decoding = false;        ///< DecoderImpl::set_factored; off: the official bits
  bool fast_attention = false;           ///< DecoderArithmetic::Fast (models/fast_decoder.h); off: the official bits
  double improve_seconds = 0.0;          ///< local search from each instance's best tour (0: off)
  int64_t improve_iterations = 0;        ///< ... or for this many solver iterations (0: off)
  solver::Method improve_method = solver::Method::Auto;

  SearchMethod search = SearchMethod::None;  ///< test-time search after (instead of) plain decoding
  int64_t search_beam = 4;                   ///< SGBS: beam width beta
  int64_t search_expansion = 4;              ///< SGBS: children per beam node gamma
  int64_t search_iterations = 200;           ///< EAS: iterations; SGBS+EAS: loops (resolved from the method's default)
  double search_seconds = 0.0;               ///< EAS, SGBS+EAS: time budget per instance (0: iterations alone)
  double search_lr = 0.0041;                 ///< EAS: Adam's learning rate
  double search_lambda = 0.013;              ///< EAS: the imitation loss's weight (resolved from the method's default)

  bool improving() const { return improve_seconds > 0 || improve_iterations > 0; }
  bool searching() const { return search != SearchMethod::None; }
  bool search_trains() const { return search_method_trains(search); }
  /// The search's budget in words ("beam 4, expansion 4"); empty without a search.
  std::string search_budget() const;

  /// Instances per chunk for instances of `size` customers.
  int64_t chunk_instances(int64_t size) const;
  /// Elements (aug x POMO x (N + 1)) of one instance of `size` customers.
  int64_t instance_elements(int64_t size) const;
};

void add_eval_keys(ConfigSchema& schema);

/// Reads and checks eval.* and data.root; errors name the key and its origin.
EvalConfig read_eval_config(const Config& config);

}  // namespace nco::train
