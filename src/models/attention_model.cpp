#include "models/attention_model.h"

#include <torch/types.h>
#include <torch/nn/module.h>

#include "core/error.h"
#include "models/blocks.h"

namespace nco::model {

AttentionModelImpl::AttentionModelImpl(const AttentionModelOptions& o) : options_(o) {
  options_.encoder.node_features = o.tw_features ? 5 : 3;
  options_.decoder.context_width = o.context_columns.empty() ? 4 : static_cast<int64_t>(o.context_columns.size());
  encoder_ = register_module("encoder", Encoder(options_.encoder));
  decoder_ = register_module("decoder", Decoder(options_.decoder));
  if (!o.context_columns.empty()) context_index_ = torch::tensor(o.context_columns, torch::kLong);
}

void AttentionModelImpl::begin(const Instance& inst, c10::optional<at::Generator> gen) {
  if (inst.protocol != Protocol::Mvmoe) {
    throw ConfigError("this backbone reads MVMoE-protocol features; the routefinder protocol needs its own backbones");
  }
  // Depot (x, y); customers (x, y, signed demand[, tw_start, tw_end]) with the windows 0 for
  // variants without them (docs/PROTOCOLS.md §4.1).
  const auto depot = inst.locs.slice(1, 0, 1);
  const auto xy = inst.locs.slice(1, 1);
  const auto demand = (inst.linehaul - inst.backhaul).slice(1, 1).unsqueeze(2);
  std::vector<at::Tensor> columns{xy, demand};
  if (options_.tw_features) {
    const auto has_tw = inst.has_tw.view({-1, 1});
    columns.push_back(torch::where(has_tw, inst.tw_start, torch::zeros_like(inst.tw_start)).slice(1, 1).unsqueeze(2));
    columns.push_back(torch::where(has_tw, inst.tw_end, torch::zeros_like(inst.tw_end)).slice(1, 1).unsqueeze(2));
  }
  aux_ = torch::zeros({});
  encoded_ = encoder_(depot, torch::cat(columns, 2), aux_, gen);
  decoder_->set_kv(encoded_);
  decoder_->begin_rollout(std::move(gen));
}

at::Tensor AttentionModelImpl::next_probs(const Env& env) {
  auto context = env.context(ContextLayout::Mvmoe);
  if (context_index_.defined()) context = context.index_select(2, context_index_);
  return decoder_->next(encoded_, env, context, aux_);
}

at::Tensor AttentionModelImpl::aux_loss() const { return aux_; }

}  // namespace nco::model
