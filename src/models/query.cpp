#include "models/query.h"

#include <map>

#include "core/error.h"
#include "core/strings.h"
#include "models/blocks.h"
#include "models/query/context_modules.h"

namespace nco::model {

namespace {

const std::map<std::string, ContextModuleFactory>& registry() {
  static const std::map<std::string, ContextModuleFactory> modules{
      {"concat", make_concat_context},
      {"carm", make_carm_context},
      {"pre_linear", make_pre_linear_context},
      {"post_linear", make_post_linear_context},
  };
  return modules;
}

}  // namespace

QueryParts ContextModule::query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) {
  return query(embeddings_at(encoded, nodes), context);
}

std::vector<std::string> context_module_names() {
  std::vector<std::string> out;
  for (const auto& [name, factory] : registry()) out.push_back(name);
  return out;
}

std::unique_ptr<ContextModule> make_context_module(const std::string& name, torch::nn::Module& owner, int64_t dim,
                                                   int64_t context_width, const QueryNames& names) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    throw ConfigError("unknown context module '" + name + "': expected one of " + join(context_module_names(), ", ") +
                      did_you_mean(name, context_module_names()));
  }
  return it->second(owner, dim, context_width, names);
}

}  // namespace nco::model
