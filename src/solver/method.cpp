#include "solver/method.h"

#include "core/error.h"
#include "core/strings.h"

namespace nco::solver {

const std::vector<MethodEntry>& method_registry() {
  static const std::vector<MethodEntry> methods = {
      {Method::Auto, "auto", "hgs on every variant and instance it serves, else sisr"},
      {Method::Sisr, "sisr", "string removals and greedy re-insertion under simulated annealing; every variant"},
      {Method::Hgs, "hgs", "hybrid genetic search with SWAP* (Vidal 2022), capacities, length limit and time warp (Vidal 2013) as penalised excess; every variant under RouteFinder's rules (mixed backhauls' load peak a penalised excess), MVMoE's without backhauls"},
  };
  return methods;
}

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& entry : method_registry()) names.emplace_back(entry.name);
  return names;
}

Method parse_method(const std::string& name) {
  for (const auto& entry : method_registry()) {
    if (name == entry.name) return entry.method;
  }
  throw ConfigError("unknown solver method '" + name + "' (one of: " + join(method_names(), ", ") + ")");
}

std::string method_help(const std::string& intro) {
  std::string help = intro;
  for (const auto& entry : method_registry()) help += std::string("\n  ") + entry.name + ": " + entry.summary;
  return help;
}

const char* method_name(Method method) {
  for (const auto& entry : method_registry()) {
    if (entry.method == method) return entry.name;
  }
  return "?";
}

}  // namespace nco::solver
