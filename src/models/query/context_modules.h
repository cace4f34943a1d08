// Internal: the factories of the built-in context modules, one file each. A new module is one
// more file and one line in the registry of query.cpp.
#pragma once

#include "models/query.h"

namespace nco::model {

std::unique_ptr<ContextModule> make_concat_context(torch::nn::Module& owner, int64_t dim, int64_t context_width,
                                                   const QueryNames& names);
std::unique_ptr<ContextModule> make_carm_context(torch::nn::Module& owner, int64_t dim, int64_t context_width,
                                                   const QueryNames& names);
std::unique_ptr<ContextModule> make_pre_linear_context(torch::nn::Module& owner, int64_t dim, int64_t context_width,
                                                   const QueryNames& names);
std::unique_ptr<ContextModule> make_post_linear_context(torch::nn::Module& owner, int64_t dim, int64_t context_width,
                                                   const QueryNames& names);

}  // namespace nco::model
