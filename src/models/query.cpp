#include "models/query.h"

#include <stdexcept>

#include "core/error.h"
#include "core/strings.h"
#include "models/blocks.h"

namespace nco::model {

QueryParts ContextModule::query_at(const at::Tensor& encoded, const at::Tensor& nodes, const at::Tensor& context) {
  return query(embeddings_at(encoded, nodes), context);
}

std::unique_ptr<ContextModule> make_context_module(const std::string& name, torch::nn::Module& owner, int64_t dim,
                                                   int64_t context_width, const QueryNames& names) {
  const ContextInfo& info = context_info(name);
  const auto* factory = std::any_cast<ContextModuleFactory>(&info.build);
  if (!factory) throw std::logic_error("context module " + name + " is registered without a model::ContextModuleFactory");
  return (*factory)(owner, dim, context_width, names);
}

}  // namespace nco::model
