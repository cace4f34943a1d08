// Named evaluation suites: the dataset + reference pairs of the paper's tables, as paths under a
// data root laid out like the published repositories. A suite is data, not code: adding one is
// one entry in suites.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "problem/variant.h"

namespace nco::train {

/// One dataset to evaluate: a file (with an optional reference file), or a generated set.
struct DatasetSpec {
  std::string name;        ///< row name in the tables, e.g. "VRPTW50", "X-n101-k25"
  std::string data;        ///< instance file (.pkl, .npz, .vrp, .txt); empty: generated
  std::string reference;   ///< reference solutions (.pkl, .npz, .sol); empty: none or in the data file
  std::string ref_name;    ///< solver of the reference ("hgs", "or_tools_200s", "lkh", "bks", ...); "" = none
  std::optional<Variant> variant;  ///< for .pkl files and generated sets
  int64_t generated_size = 0;      ///< > 0: generate instances of this many customers
  int64_t generated_capacity = 0;  ///< their vehicle capacity (0: the protocol's for the size)
  /// Suites list every dataset the paper uses; some are absent from the public copies (e.g. the
  /// MVMoE N=100 TW instance files). Those are skipped with a warning instead of failing the suite.
  bool skip_if_missing = false;
  /// The reference file may be absent (then the set is evaluated without one).
  bool reference_optional = false;
};

std::vector<std::string> suite_names();
/// One line per suite for --help.
std::string suite_help();

/// The datasets of `suite` under `root`. Throws ConfigError naming the known suites.
std::vector<DatasetSpec> suite_datasets(const std::string& suite, const std::string& root);

}  // namespace nco::train
