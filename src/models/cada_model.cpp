#include "models/cada_model.h"

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/functional/normalization.h>  // normalization.h uses it without including it
#include <torch/nn/modules/normalization.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/activation.h>

#include "core/error.h"
#include "models/blocks.h"
#include "models/features.h"

namespace nco::model {

CadaModelImpl::CadaModelImpl(const CadaOptions& o) : options_(o) {
  const int64_t d = o.layer.embedding, layers = o.layer.layers;
  options_.layer.norm1_name = "normalization_1";
  options_.layer.norm2_name = "normalization_2";
  options_.layer.ffn_name = "feed_forward";
  options_.layer.ffn = "swiglu";
  options_.layer.norm = NormKind::Rms;
  options_.decoder.context_width = 5;
  // State-dict order of the official code: encoder, decoder, prompt_net.
  encoder_ = register_module("encoder", std::make_shared<torch::nn::Module>("CadaEncoder"));
  embedding_depot = encoder_->register_module("embedding_depot", torch::nn::Linear(3, d));
  embedding_node = encoder_->register_module("embedding_node", torch::nn::Linear(7, d));
  sparse_ = encoder_->register_module("layers", torch::nn::ModuleList());
  global_ = encoder_->register_module("layers2", torch::nn::ModuleList());
  to_sparse_ = encoder_->register_module("layers1combine", torch::nn::ModuleList());
  to_global_ = encoder_->register_module("layers2combine", torch::nn::ModuleList());
  EncoderOptions dense = options_.layer;
  dense.sparse_topk = 0;
  for (int64_t i = 0; i < layers; ++i) {
    sparse_->push_back(EncoderLayer(options_.layer, false));
    global_->push_back(EncoderLayer(dense, false));
    to_sparse_->push_back(torch::nn::Linear(d, d));
    if (i + 1 < layers) to_global_->push_back(torch::nn::Linear(d, d));
  }
  decoder_ = register_module("decoder", Decoder(options_.decoder));

  // PromptNet: Linear(5 -> d, no bias, U(0,1) init) -> LayerNorm -> Linear -> ReLU -> Linear(d -> 16)
  // -> LayerNorm -> Linear(16 -> d); the biased linears start N(0, 0.01^2) with zero bias.
  prompt_net_ = register_module("prompt_net", std::make_shared<torch::nn::Module>("PromptNet"));
  prompt_layers_ = prompt_net_->register_module(
      "model", torch::nn::Sequential(linear_no_bias(5, d), torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})),
                                     torch::nn::Linear(d, d), torch::nn::ReLU(), torch::nn::Linear(d, o.prompt_hidden),
                                     torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.prompt_hidden})),
                                     torch::nn::Linear(o.prompt_hidden, d)));
  torch::NoGradGuard no_grad;
  prompt_layers_[0]->as<torch::nn::LinearImpl>()->weight.uniform_(0, 1);
  for (std::size_t i : {2u, 4u, 6u}) {
    auto* linear = prompt_layers_[i]->as<torch::nn::LinearImpl>();
    linear->weight.normal_(0, 0.01);
    linear->bias.zero_();
  }
}

at::Tensor CadaModelImpl::prompt(const Instance& inst) { return prompt_layers_->forward(cada_prompt_flags(inst)).unsqueeze(1); }

void CadaModelImpl::begin(const Instance& inst, c10::optional<at::Generator> gen) {
  if (inst.protocol != Protocol::RouteFinder) throw ConfigError("CaDA runs on the routefinder protocol (env.protocol=routefinder)");
  const auto [depot, customers] = baseline_features(inst, true);
  const int64_t nodes = inst.size() + 1, layers = options_.layer.layers;
  aux_ = torch::zeros({});
  auto sparse = torch::cat({embedding_depot(depot), embedding_node(customers)}, 1);
  auto global = torch::cat({sparse, prompt(inst)}, 1);  // the prompt joins the global branch only
  for (int64_t i = 0; i < layers; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    sparse = sparse_[ui]->as<EncoderLayerImpl>()->forward(sparse, aux_, gen);
    global = global_[ui]->as<EncoderLayerImpl>()->forward(global, aux_, gen);
    // Global -> sparse first; then the updated sparse branch -> global (not after the last layer;
    // the prompt token is never fused).
    sparse = sparse + to_sparse_[ui]->as<torch::nn::LinearImpl>()->forward(global.slice(1, 0, nodes));
    if (i + 1 < layers) {
      global = torch::cat({global.slice(1, 0, nodes) + to_global_[ui]->as<torch::nn::LinearImpl>()->forward(sparse),
                           global.slice(1, nodes)},
                          1);
    }
  }
  encoded_ = sparse;
  decoder_->set_kv(encoded_);
  decoder_->begin_rollout(std::move(gen));
}

at::Tensor CadaModelImpl::next_probs(const Env& env) {
  return decoder_->next(encoded_, env, env.context(ContextLayout::Cada), aux_);
}

}  // namespace nco::model
