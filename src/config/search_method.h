// The test-time search methods of nco-eval, in one registry: what --help lists, what the config
// key eval.search.method accepts, and what its errors name. The methods themselves are in
// src/search/ (docs/SEARCH.md).
#pragma once

#include <string>
#include <vector>

namespace nco::train {

enum class SearchMethod {
  None,  ///< the decoding of eval.decode alone (greedy or sampling)
  Sgbs,     ///< simulation-guided beam search (search/sgbs.h)
  EasEmb,   ///< efficient active search of the pointer's node embeddings (search/eas.h)
  EasLay,   ///< efficient active search of an added residual layer (search/eas.h)
  SgbsEas,  ///< EAS-Lay and SGBS in turns (search/sgbs_eas.h)
};

struct SearchMethodEntry {
  SearchMethod method;
  const char* name;
  const char* summary;
  bool trains = false;  ///< trains per-instance parameters, so it needs autograd at test time
};

/// Every method, in the order help lists them.
const std::vector<SearchMethodEntry>& search_method_registry();
std::vector<std::string> search_method_names();
/// Throws ConfigError naming `name` and the valid names.
SearchMethod parse_search_method(const std::string& name);
const char* search_method_name(SearchMethod method);
/// Whether the method trains parameters at test time (EAS): it then runs with autograd on.
bool search_method_trains(SearchMethod method);

}  // namespace nco::train
