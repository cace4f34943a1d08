// The classical solver's methods, in one registry: what --help lists, what nco-solve --method and
// the config key eval.improve.method accept, and what their errors name.
#pragma once

#include <string>
#include <vector>

namespace nco::solver {

enum class Method {
  Auto,  ///< HGS where it applies (no mixed backhauls; B only under RouteFinder's rules), else SISR
  Sisr,  ///< string removals and greedy re-insertion under simulated annealing (search.h)
  Hgs,   ///< hybrid genetic search with SWAP* (hgs.h)
};

struct MethodEntry {
  Method method;
  const char* name;
  const char* summary;
};

/// Every method, in the order help lists them.
const std::vector<MethodEntry>& method_registry();
std::vector<std::string> method_names();
/// Throws ConfigError naming `name` and the valid names.
Method parse_method(const std::string& name);
const char* method_name(Method method);
/// `intro` and one line per method, "  name: summary", for --help.
std::string method_help(const std::string& intro);

}  // namespace nco::solver
