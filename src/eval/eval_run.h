// One evaluation as nco-eval runs it: a model over a list of datasets, one after another, with
// the summary and per-instance CSVs rewritten after every dataset (so a long suite stopped
// half-way keeps what it finished). nco-eval and nco-sweep's eval stage both run this.
#pragma once

#include <string>
#include <vector>

#include "models/checkpoint.h"
#include "config/eval_config.h"
#include "config/eval_report.h"
#include "config/suites.h"

namespace nco::train {

/// --data / --reference pairs as datasets ("none": no reference; `variant` for .pkl files whose
/// name does not tell it). Throws ConfigError on unpaired references.
std::vector<DatasetSpec> explicit_datasets(const std::vector<std::string>& data, const std::vector<std::string>& references,
                                           const std::string& variant);

/// The explicit datasets, then those of eval.suite (if set). Throws ConfigError if there are none.
std::vector<DatasetSpec> evaluation_datasets(const EvalConfig& eval, const std::vector<std::string>& data,
                                             const std::vector<std::string>& references, const std::string& variant);

struct EvalOutputs {
  std::string summary_csv;       ///< "" = not written
  std::string per_instance_csv;  ///< "" = not written
};

/// Evaluates `model` on every dataset (a suite's datasets absent from the public copies are
/// skipped with a warning) and returns the summary rows. `checkpoint` labels the rows. Throws
/// DataError if none of the datasets exists.
class Communicator;

/// With a `communicator`, every rank decodes its share of each dataset (evaluate()) and all get
/// the rows; give the outputs to rank 0 only.
std::vector<SummaryRow> evaluate_datasets(const model::LoadedModel& model, const std::string& checkpoint,
                                          const std::vector<DatasetSpec>& datasets, const EvalConfig& eval,
                                          const EvalOutputs& outputs, Communicator* communicator = nullptr);

}  // namespace nco::train
