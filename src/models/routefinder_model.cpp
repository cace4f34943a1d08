#include "models/routefinder_model.h"

#include <torch/types.h>
#include <torch/nn/module.h>

#include "core/error.h"
#include "models/blocks.h"
#include "models/features.h"

namespace nco::model {

RouteFinderModelImpl::RouteFinderModelImpl(const RouteFinderModelOptions& o) : options_(o) {
  const int64_t d = o.encoder.embedding;
  options_.decoder.rl4co_layout = true;
  options_.decoder.context_width = o.rf_features ? 3 : 4;
  encoder_ = register_module("encoder", std::make_shared<torch::nn::Module>("RouteFinderEncoder"));
  init_embedding_ = encoder_->register_module("init_embedding", std::make_shared<torch::nn::Module>("InitEmbedding"));
  project_global_feats = init_embedding_->register_module("project_global_feats", linear_no_bias(o.rf_features ? 5 : 2, d));
  project_customers_feats = init_embedding_->register_module("project_customers_feats", linear_no_bias(7, d));
  stack_ = std::make_unique<TransformerStack>(*encoder_, o.encoder);
  decoder_ = register_module("decoder", Decoder(options_.decoder));
}

void RouteFinderModelImpl::begin(const Instance& inst, c10::optional<at::Generator> gen) {
  if (inst.protocol != Protocol::RouteFinder) {
    throw ConfigError("RouteFinder's models run on the routefinder protocol (env.protocol=routefinder)");
  }
  const auto [depot, customers] = options_.rf_features ? routefinder_features(inst) : baseline_features(inst, false);
  aux_ = torch::zeros({});
  encoded_ = stack_->forward(torch::cat({project_global_feats(depot), project_customers_feats(customers)}, 1), aux_, gen);
  decoder_->set_kv(encoded_);
  decoder_->begin_rollout(std::move(gen));
}

at::Tensor RouteFinderModelImpl::next_probs(const Env& env) {
  const auto context = env.context(options_.rf_features ? ContextLayout::RouteFinder : ContextLayout::RouteFinderBaseline);
  return decoder_->next(encoded_, env, context, aux_);
}

}  // namespace nco::model
