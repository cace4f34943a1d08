// Internal: the built-in context modules, one file each. Each file registers its module and the
// strategy presets built on it (catalog.h); models/builtins/builtins.cpp calls each once.
#pragma once

#include <memory>

#include "models/query.h"

namespace nco::model {

/// The factory of a context module class constructed as Module(owner, dim, context_width, names).
template <class Module>
ContextModuleFactory context_factory() {
  return [](torch::nn::Module& owner, int64_t dim, int64_t context_width, const QueryNames& names) {
    return std::unique_ptr<ContextModule>(std::make_unique<Module>(owner, dim, context_width, names));
  };
}

void register_concat_context();
void register_carm_context();
void register_pre_linear_context();
void register_post_linear_context();

}  // namespace nco::model
