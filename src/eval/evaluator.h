// Evaluation as the official testers do it (docs/PROTOCOLS.md §8):
// x8 dihedral augmentation, greedy decoding from every POMO start, the best tour per instance
// (over starts, then over transforms), in chunks of instances so that N=1000 x8 fits in a few
// GB, under InferenceMode.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "envs/instance.h"
#include "problem/solutions.h"
#include "models/model.h"
#include "config/eval_config.h"
#include "config/gaps.h"
#include "config/suites.h"

namespace nco::train {

/// A dataset ready to decode: its instances [offset, offset + num), their references and how
/// env costs convert to the file's units.
struct LoadedDataset {
  DatasetSpec spec;
  Instance instances;
  int64_t first_index = 0;            ///< file index of instances row 0
  std::optional<SolutionSet> references;  ///< aligned with `instances`
  /// Per instance, whether the env's rules refuse its reference tour; empty where the references
  /// carry no tours to replay.
  std::vector<char> reference_refused;
  double cost_scale = 1.0;
  double cost_rounding_scale = 0.0;
  std::string variant;                ///< variant name ("mixed" if the rows differ)
};

/// Reads (or generates) `spec` for a model of `protocol`. Throws DataError/ConfigError naming the
/// file: missing files, a reference file whose record count differs from the instance file's,
/// instances no route can serve.
LoadedDataset load_dataset(const DatasetSpec& spec, Protocol protocol, const EvalConfig& config);

struct DatasetResult {
  std::vector<InstanceScore> scores;  ///< one per instance, in file order
  double seconds = 0.0;               ///< decoding time (loading excluded)
  int64_t decode_steps = 0;           ///< env steps summed over the chunks' rollouts (with eval.search: the model's decoding calls)
  int64_t rollouts = 0;               ///< chunks decoded
  int workers = 1;                    ///< cores that decoded them
  double search_iterations = 0.0;     ///< EAS, SGBS+EAS: iterations (loops) per instance and augmentation, mean
};

/// Called after each task with (instances done, instances total, the mean gap so far over the
/// finished instances that have a reference; NaN before there is one).
using EvalProgress = std::function<void(int64_t, int64_t, double)>;

class Communicator;

/// With a `communicator` (distributed.h) every rank decodes its share of the tasks and all ranks
/// end with every instance's scores, the same as one process (the cut changes no result). A
/// model that couples its batch (MVMoE-L) is decoded whole on every rank.
DatasetResult evaluate(model::RoutingModelImpl& model, const LoadedDataset& data, const EvalConfig& config,
                       const EvalProgress& progress = {}, Communicator* communicator = nullptr);

}  // namespace nco::train
