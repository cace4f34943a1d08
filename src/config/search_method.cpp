#include "config/search_method.h"

#include "core/error.h"
#include "core/strings.h"

namespace nco::train {

const std::vector<SearchMethodEntry>& search_method_registry() {
  static const std::vector<SearchMethodEntry> methods = {
      {SearchMethod::None, "none", "no search: eval.decode's tours"},
      {SearchMethod::Sgbs, "sgbs",
       "simulation-guided beam search (Choo et al. 2022): a beam of eval.search.beam nodes, each expanding its "
       "eval.search.expansion most probable children, every child completed greedily to rank it"},
  };
  return methods;
}

std::vector<std::string> search_method_names() {
  std::vector<std::string> names;
  for (const auto& entry : search_method_registry()) names.emplace_back(entry.name);
  return names;
}

SearchMethod parse_search_method(const std::string& name) {
  for (const auto& entry : search_method_registry()) {
    if (name == entry.name) return entry.method;
  }
  throw ConfigError("unknown search method '" + name + "' (one of: " + join(search_method_names(), ", ") + ")");
}

const char* search_method_name(SearchMethod method) {
  for (const auto& entry : search_method_registry()) {
    if (entry.method == method) return entry.name;
  }
  return "?";
}

}  // namespace nco::train
