// RouteFinder's models on the RouteFinder protocol: RF-TE (Berto et al. 2025) and RouteFinder's
// own MTPOMO and MVMoE baselines. An RL4CO encoder (transformer.h) over the init embedding of the
// model's feature layout, and the decoder of decoder.h in RL4CO's layout.
#pragma once

#include <memory>

#include "models/decoder.h"
#include "models/model.h"
#include "models/transformer.h"

namespace nco::model {

struct RouteFinderModelOptions {
  TransformerOptions encoder;
  DecoderOptions decoder;
  bool rf_features = true;  ///< RF-TE's features and C_t (m = 3); else the baselines' (m = 4)
};

class RouteFinderModelImpl : public RoutingModelImpl {
 public:
  explicit RouteFinderModelImpl(const RouteFinderModelOptions& o);

  void begin(const Instance& instance, c10::optional<at::Generator> gen) override;
  at::Tensor next_probs(const Env& env) override;
  at::Tensor aux_loss() const override { return aux_; }
  DecoderImpl& light_decoder() override { return *decoder_; }
  const at::Tensor& node_embeddings() const override { return encoded_; }

  Decoder& decoder() { return decoder_; }
  /// The encoder output of the current batch (B, N+1, d).
  const at::Tensor& encoded() const { return encoded_; }

 private:
  RouteFinderModelOptions options_;
  std::shared_ptr<torch::nn::Module> encoder_, init_embedding_;
  torch::nn::Linear project_global_feats{nullptr}, project_customers_feats{nullptr};
  std::unique_ptr<TransformerStack> stack_;
  Decoder decoder_{nullptr};
  at::Tensor encoded_, aux_;
};

}  // namespace nco::model
