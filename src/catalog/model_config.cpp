#include "catalog/model_config.h"

#include "problem/env_config.h"

#include "core/error.h"
#include "core/strings.h"

namespace nco::model {

bool training_batch_separable(const ModelConfig& c) { return c.norm != "batch"; }

bool training_shards_sum_balance(const ModelConfig& c) {
  const BatchCoupling k = backbone_info(c.backbone).training_coupling;
  return k == BatchCoupling::BalanceSums || k == BatchCoupling::SharedGate;
}

bool training_shards_share_gate(const ModelConfig& c) {
  return backbone_info(c.backbone).training_coupling == BatchCoupling::SharedGate;
}

bool eval_chunks_independent(const ModelConfig& c) { return !backbone_info(c.backbone).couples_eval_batch; }

int64_t official_swiglu_width(int64_t embedding_dim) {
  const int64_t width = 8 * embedding_dim / 3;
  return (width + 255) / 256 * 256;
}

std::string official_shape_mismatch(const ModelConfig& c) {
  const OfficialFormat format = backbone_info(c.backbone).official;
  if (format != OfficialFormat::RouteFinder && format != OfficialFormat::Cada) return "";
  const int64_t official = official_swiglu_width(c.embedding);
  if (c.ff_hidden == official) return "";
  return "model.ff_hidden is " + std::to_string(c.ff_hidden) + ", but the official " + c.backbone +
         " class derives its SwiGLU width from the embedding size: " + std::to_string(official) + " at model.embedding_dim " +
         std::to_string(c.embedding) + "; it cannot build this model (train with model.ff_hidden=" + std::to_string(official) + ")";
}

namespace {

/// "name (summary), ..." of a registry's entries, for a key's help.
template <class Registry>
std::string listed(const Registry& registry) {
  std::vector<std::string> parts;
  for (const auto& e : registry.entries()) parts.push_back(e.summary.empty() ? e.name : e.name + " (" + e.summary + ")");
  return join(parts, "; ");
}

/// The names of the backbones that `pick` selects, for help texts that concern only those.
template <class Pick>
std::string backbones_where(Pick pick) {
  std::vector<std::string> out;
  for (const auto& b : backbone_registry().entries()) {
    if (pick(b)) out.push_back(b.name);
  }
  return join(out, ", ");
}

bool has_official_swiglu(const BackboneInfo& b) {
  return b.official == OfficialFormat::RouteFinder || b.official == OfficialFormat::Cada;
}

}  // namespace

void add_model_keys(ConfigSchema& s) {
  std::string preset_help = "decoder query strategy preset: " + listed(strategy_registry());
  s.add({"model.backbone", ValueType::String, default_backbone().name, "solver backbone: " + listed(backbone_registry()),
         backbone_names()});
  s.add({"model.strategy", ValueType::String, QueryStrategy::original().name(), preset_help,
         QueryStrategy::preset_names()});
  s.add({"model.attention_mask", ValueType::String, "~",
         "override the preset's decoder attention mask: feasible (PRE), unvisited (FGE), or feasible_bias (CaDA's "
         "official +1 on feasible nodes)",
         attention_mask_names(), true});
  s.add({"model.context", ValueType::String, "~", "override the preset's context module: " + listed(context_registry()),
         context_module_names(), true});
  s.add({"model.embedding_dim", ValueType::Int, "128", "embedding size d"});
  s.add({"model.heads", ValueType::Int, "8", "attention heads"});
  s.add({"model.encoder_layers", ValueType::Int, "6", "encoder layers"});
  s.add({"model.ff_hidden", ValueType::Int, "512",
         "feed-forward hidden width (" + backbones_where(has_official_swiglu) + ": the SwiGLU width; their official classes derive it from the embedding "
         "size, floor(8 d / 3) rounded up to a multiple of 256: 256 at d = 64, 512 at d = 128, and only that width exports "
         "with nco-import --to official)"});
  s.add({"model.logit_clipping", ValueType::Float, "10", "C in C tanh(.) of the pointer logits"});
  s.add({"model.experts", ValueType::Int, "4", "MoE experts (" + backbones_where([](const BackboneInfo& b) { return b.mixture_of_experts; }) + ")"});
  s.add({"model.topk", ValueType::Int, "2", "experts per token"});
  s.add({"model.norm", ValueType::String, "~", "encoder norm; null = the backbone's (instance; ReLD's: none)",
         {"instance", "batch", "rms", "none"}, true});
  s.add({"model.idt", ValueType::Bool, "true", "ReLD's decoder: keep the identity mapping h_last + W_idt C_t (false: CARM w/o IDT)"});
  s.add({"model.carm_residual", ValueType::String, "after_projection",
         "where CARM's (and PreLinear's) residual h_M joins the attention: after its output projection (inferred, "
         "default) or before it",
         {"after_projection", "before_projection"}});
  s.add({"model.carm_init", ValueType::String, "default",
         "init of CARM's W_gamma, W_beta: PyTorch's default or zero (not stated by the paper)", {"default", "zero"}});
  s.add({"model.task", ValueType::String, "~", "single-task backbones (" + backbones_where([](const BackboneInfo& b) { return b.single_task; }) +
             "): the variant; null = the single env.variants entry", {},
         true});
}

ModelConfig read_model_config(const Config& config, Protocol protocol, const std::vector<Variant>& env_variants) {
  ModelConfig c;
  c.protocol = protocol;
  c.backbone = config.get_string("model.backbone");
  c.strategy = QueryStrategy::preset(config.get_string("model.strategy"));
  if (!config.is_null("model.attention_mask")) c.strategy.mask = parse_attention_mask(config.get_string("model.attention_mask"));
  if (!config.is_null("model.context")) c.strategy.context = config.get_string("model.context");
  c.embedding = config.get_int_at_least("model.embedding_dim", 1);
  c.heads = config.get_int_at_least("model.heads", 1);
  c.encoder_layers = config.get_int_at_least("model.encoder_layers", 1);
  c.ff_hidden = config.get_int_at_least("model.ff_hidden", 1);
  c.logit_clipping = config.get_float("model.logit_clipping");
  c.experts = config.get_int_at_least("model.experts", 1);
  c.topk = config.get_int_at_least("model.topk", 1);
  if (!config.is_null("model.norm")) c.norm = config.get_string("model.norm");
  c.idt = config.get_bool("model.idt");
  c.residual_before_projection = config.get_string("model.carm_residual") == "before_projection";
  c.carm_zero_init = config.get_string("model.carm_init") == "zero";
  if (c.embedding % c.heads != 0) {
    throw ConfigError(config.origin("model.heads") + ": model.embedding_dim " + std::to_string(c.embedding) +
                      " is not divisible by model.heads " + std::to_string(c.heads));
  }
  if (c.topk > c.experts) throw ConfigError(config.origin("model.topk") + ": model.topk exceeds model.experts");
  if (!config.is_null("model.task")) {
    c.task = Variant::parse(config.get_string("model.task"));
  } else if (backbone_info(c.backbone).single_task) {
    if (env_variants.size() != 1) {
      throw ConfigError("backbone " + c.backbone + " is single-task: set model.task, or give env.variants exactly one variant");
    }
    c.task = env_variants.front();
  }
  return c;
}

const ConfigSchema& model_file_schema() {
  static const ConfigSchema schema = [] {
    ConfigSchema s;
    add_env_keys(s);
    add_model_keys(s);
    return s;
  }();
  return schema;
}

std::vector<std::string> model_config_assignments(const ModelConfig& c) {
  std::vector<std::string> out{
      "env.protocol=" + protocol_name(c.protocol),
      "model.backbone=" + c.backbone,
      "model.attention_mask=" + attention_mask_name(c.strategy.mask),
      "model.context=" + c.strategy.context,
      "model.embedding_dim=" + std::to_string(c.embedding),
      "model.heads=" + std::to_string(c.heads),
      "model.encoder_layers=" + std::to_string(c.encoder_layers),
      "model.ff_hidden=" + std::to_string(c.ff_hidden),
      "model.logit_clipping=" + format_double(c.logit_clipping),
      "model.experts=" + std::to_string(c.experts),
      "model.topk=" + std::to_string(c.topk),
      "model.norm=" + (c.norm.empty() ? std::string("~") : c.norm),
      std::string("model.idt=") + (c.idt ? "true" : "false"),
      std::string("model.carm_residual=") + (c.residual_before_projection ? "before_projection" : "after_projection"),
      std::string("model.carm_init=") + (c.carm_zero_init ? "zero" : "default"),
      "model.task=" + (c.task ? c.task->name() : std::string("~")),
  };
  return out;
}

}  // namespace nco::model
