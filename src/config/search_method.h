// The test-time search methods of nco-eval, in one registry: what --help lists, what the config
// key eval.search.method accepts, and what its errors name. The methods themselves are in
// src/search/ (docs/SEARCH.md).
#pragma once

#include <string>
#include <vector>

namespace nco::train {

enum class SearchMethod {
  None,  ///< the decoding of eval.decode alone (greedy or sampling)
  Sgbs,  ///< simulation-guided beam search (search/sgbs.h)
};

struct SearchMethodEntry {
  SearchMethod method;
  const char* name;
  const char* summary;
};

/// Every method, in the order help lists them.
const std::vector<SearchMethodEntry>& search_method_registry();
std::vector<std::string> search_method_names();
/// Throws ConfigError naming `name` and the valid names.
SearchMethod parse_search_method(const std::string& name);
const char* search_method_name(SearchMethod method);

}  // namespace nco::train
