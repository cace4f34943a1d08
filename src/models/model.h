// What a policy needs from a model, and how models are built from a configuration.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ATen/core/Generator.h>
#include <torch/nn/module.h>

#include "envs/env.h"
#include "problem/variant.h"
#include "catalog/model_config.h"
#include "models/arithmetic.h"

namespace nco::model {

class DecoderImpl;

/// A constructive routing policy network: encodes a batch once, then gives next-node
/// probabilities for the environment's state, step after step.
class RoutingModelImpl : public torch::nn::Module {
 public:
  /// Encodes `instance` and starts a rollout. `gen` feeds every draw the network itself makes
  /// (MoE gating noise in training, MVMoE-L's dense/MoE choice).
  virtual void begin(const Instance& instance, c10::optional<at::Generator> gen) = 0;
  /// (B, P, N+1) probabilities of the next node; zero wherever env.feasible() is false.
  virtual at::Tensor next_probs(const Env& env) = 0;
  /// The MoE load-balancing losses of the rollout so far (a 0-d tensor; 0 without MoE).
  virtual at::Tensor aux_loss() const = 0;

  /// For analysis (nco-analyze): the light decoder whose steps build the state embedding, and
  /// H^(L), the encoder output of the current batch (B, N+1, d).
  virtual DecoderImpl& light_decoder() = 0;
  virtual const at::Tensor& node_embeddings() const = 0;

  /// The arithmetic of the decoder's glimpse and pointer and of the encoders' self-attention
  /// (arithmetic.h); a rollout sets it before it encodes. `fused_encoder_under_autograd`: with
  /// Fast, the encoders' self-attention takes the fused kernels while gradients are recorded too
  /// (train.fast_encoder); `fused_pointer_under_autograd`: the decoder's pointer likewise
  /// (train.fast_pointer).
  void set_arithmetic(DecoderArithmetic arithmetic, bool fused_encoder_under_autograd = false,
                      bool fused_pointer_under_autograd = false);

  /// The architecture it was built from (set by build_model).
  const ModelConfig& config() const { return config_; }

 private:
  friend std::shared_ptr<RoutingModelImpl> build_model(const ModelConfig& config);
  ModelConfig config_;
};

using BackboneFactory = std::function<std::shared_ptr<RoutingModelImpl>(const ModelConfig&)>;

/// Builds a model of a registered backbone (catalog.h). Throws ConfigError naming the known ones.
std::shared_ptr<RoutingModelImpl> build_model(const ModelConfig& config);

/// A second model with `model`'s architecture, weights (copied, not shared) and train/eval mode.
/// A model keeps the state of its current rollout (encoder output, cached keys), so concurrent
/// rollouts need one replica each.
std::shared_ptr<RoutingModelImpl> replicate(const RoutingModelImpl& model);

/// Copies `from`'s parameters and buffers into `to` (same architecture).
void copy_weights(const RoutingModelImpl& from, RoutingModelImpl& to);

/// Number of trainable parameters.
int64_t parameter_count(const torch::nn::Module& model);

/// The module tree with parameter counts, last line "parameters: N".
std::string describe(const torch::nn::Module& model, const std::string& name = "model");

}  // namespace nco::model
