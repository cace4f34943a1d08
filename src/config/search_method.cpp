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
      {SearchMethod::EasEmb, "eas-emb",
       "efficient active search (Hottung et al. 2022) of the node embeddings the pointer scores with, per instance, "
       "for eval.search.iterations sampled iterations from the greedy start", true},
      {SearchMethod::EasLay, "eas-lay",
       "efficient active search of a residual layer added before the pointer, per instance (the trained model frozen)",
       true},
      {SearchMethod::SgbsEas, "sgbs-eas",
       "SGBS+EAS (Choo et al. 2022): eval.search.iterations loops of one EAS-Lay iteration and one SGBS with the adapted "
       "decoder, sharing the incumbent", true},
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

bool search_method_trains(SearchMethod method) {
  for (const auto& entry : search_method_registry()) {
    if (entry.method == method) return entry.trains;
  }
  return false;
}

}  // namespace nco::train
