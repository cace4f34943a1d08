#include "models/model.h"

#include <sstream>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>

#include "core/error.h"
#include "core/strings.h"
#include "models/decoder.h"
#include "models/fast_encoder.h"

namespace nco::model {

namespace {

int64_t own_parameters(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.named_parameters(false)) n += p.value().numel();
  return n;
}

void describe_into(const torch::nn::Module& m, const std::string& name, int depth, std::ostringstream& out) {
  out << std::string(2 * static_cast<std::size_t>(depth), ' ') << name << " (" << m.name() << ")";
  const int64_t total = parameter_count(m);
  if (total) out << "  " << total << " parameters";
  out << "\n";
  for (const auto& child : m.named_children()) describe_into(*child.value(), child.key(), depth + 1, out);
  if (own_parameters(m) && !m.named_children().is_empty()) {
    for (const auto& p : m.named_parameters(false)) {
      out << std::string(2 * static_cast<std::size_t>(depth + 1), ' ') << p.key() << " " << p.value().sizes() << "\n";
    }
  }
}

}  // namespace

std::shared_ptr<RoutingModelImpl> build_model(const ModelConfig& config) {
  const BackboneInfo& info = backbone_info(config.backbone);
  const auto* factory = std::any_cast<BackboneFactory>(&info.build);
  if (!factory) throw std::logic_error("backbone " + info.name + " is registered without a model::BackboneFactory");
  auto model = (*factory)(config);
  model->config_ = config;
  if (config.carm_zero_init) {
    torch::NoGradGuard no_grad;
    for (auto& p : model->named_parameters()) {
      if (p.key().find("carm_Wgamma") != std::string::npos || p.key().find("carm_Wbeta") != std::string::npos) p.value().zero_();
    }
  }
  return model;
}

void copy_weights(const RoutingModelImpl& from, RoutingModelImpl& to) {
  torch::NoGradGuard no_grad;
  const auto source_params = from.parameters(), target_params = to.parameters();
  const auto source_buffers = from.buffers(), target_buffers = to.buffers();
  if (source_params.size() != target_params.size() || source_buffers.size() != target_buffers.size()) {
    throw Error("copy_weights: the two models have different architectures");
  }
  for (std::size_t i = 0; i < source_params.size(); ++i) target_params[i].copy_(source_params[i]);
  for (std::size_t i = 0; i < source_buffers.size(); ++i) target_buffers[i].copy_(source_buffers[i]);
}

std::shared_ptr<RoutingModelImpl> replicate(const RoutingModelImpl& model) {
  // Building initialises weights from the default generator; a replica must not move it (the
  // next model a program builds from a seed would get other weights).
  auto default_generator = at::detail::getDefaultCPUGenerator();
  const auto generator_state = default_generator.get_state();
  auto copy = build_model(model.config());
  default_generator.set_state(generator_state);
  copy_weights(model, *copy);
  copy->train(model.is_training());
  return copy;
}

void RoutingModelImpl::set_arithmetic(DecoderArithmetic arithmetic, bool fused_encoder_under_autograd,
                                      bool fused_pointer_under_autograd) {
  light_decoder().set_arithmetic(arithmetic, fused_pointer_under_autograd);
  set_attention_arithmetic(*this, arithmetic, fused_encoder_under_autograd);
}

int64_t parameter_count(const torch::nn::Module& model) {
  int64_t n = 0;
  for (const auto& p : model.parameters()) n += p.numel();
  return n;
}

std::string describe(const torch::nn::Module& model, const std::string& name) {
  std::ostringstream out;
  describe_into(model, name, 0, out);
  out << "parameters: " << parameter_count(model) << "\n";
  return out.str();
}

}  // namespace nco::model
