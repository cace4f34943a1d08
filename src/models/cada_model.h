// CaDA (Li et al. 2025) on the RouteFinder protocol: a constraint prompt from the variant flags,
// a dual-branch encoder (a sparse top-k branch over the nodes and a global branch over the nodes
// plus the prompt token, fused by linear layers after every layer), and the POMO-family decoder
// over CaDA's five context variables (docs/PROTOCOLS.md §4.2, §5.7).
#pragma once

#include <torch/nn/modules/container/modulelist.h>
#include <torch/nn/modules/container/sequential.h>

#include "models/decoder.h"
#include "models/encoder.h"
#include "models/model.h"

namespace nco::model {

struct CadaOptions {
  EncoderOptions layer;   ///< both branches' layers (post-norm RMSNorm + SwiGLU)
  DecoderOptions decoder;
  int64_t prompt_hidden = 16;
};

class CadaModelImpl : public RoutingModelImpl {
 public:
  explicit CadaModelImpl(const CadaOptions& o);

  void begin(const Instance& instance, c10::optional<at::Generator> gen) override;
  at::Tensor next_probs(const Env& env) override;
  at::Tensor aux_loss() const override { return aux_; }
  DecoderImpl& light_decoder() override { return *decoder_; }
  const at::Tensor& node_embeddings() const override { return encoded_; }

  Decoder& decoder() { return decoder_; }
  /// The encoder output of the current batch (B, N+1, d).
  const at::Tensor& encoded() const { return encoded_; }

  /// The prompt token of each instance (B, 1, d), from [1 - O, O, TW, L, B].
  at::Tensor prompt(const Instance& instance);

 private:
  CadaOptions options_;
  std::shared_ptr<torch::nn::Module> encoder_, prompt_net_;
  torch::nn::Linear embedding_depot{nullptr}, embedding_node{nullptr};
  torch::nn::ModuleList sparse_{nullptr}, global_{nullptr}, to_sparse_{nullptr}, to_global_{nullptr};
  torch::nn::Sequential prompt_layers_{nullptr};
  Decoder decoder_{nullptr};
  at::Tensor encoded_, aux_;
};

}  // namespace nco::model
