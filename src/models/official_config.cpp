// The architecture an official checkpoint implies, read from its tensors' names and shapes, per
// official layout (model_config.h: OfficialFormat). What the tensors cannot tell (the head count;
// RF-TE's pre-norm, which has no parameters of its own) is the official configuration's.
#include <torch/types.h>

#include "core/error.h"
#include "models/checkpoint.h"

namespace nco::model {

namespace {

struct TensorLookup {
  const NamedTensors& state;
  const std::string& backbone;
  const std::string& source;

  const at::Tensor* find(const std::string& name) const { return find_tensor(state, name); }
  const at::Tensor& need(const std::string& name) const {
    const at::Tensor* t = find(name);
    if (!t) throw DataError(source + ": not a " + backbone + " checkpoint: no tensor '" + name + "'");
    return *t;
  }
  /// How many of prefix0..., prefix1..., ... exist (the layers of a stack).
  int64_t count(const std::string& prefix, const std::string& suffix) const {
    int64_t n = 0;
    while (find(prefix + std::to_string(n) + suffix)) ++n;
    return n;
  }
  void require_width(const std::string& name, int64_t dim, int64_t want, const std::string& what) const {
    const int64_t got = need(name).size(dim);
    if (got != want) {
      throw DataError(source + ": " + name + " has " + std::to_string(got) + " " + what + ", " + backbone + " takes " +
                      std::to_string(want));
    }
  }
};

ModelConfig infer_pomo_family(const NamedTensors& state, const std::string& backbone, int64_t heads, const std::string& source) {
  const TensorLookup t{state, backbone, source};
  ModelConfig c;
  c.backbone = backbone;
  c.heads = heads;
  c.embedding = t.need("encoder.embedding_depot.weight").size(0);
  c.encoder_layers = t.count("encoder.layers.", ".Wq.weight");
  if (c.encoder_layers == 0) throw DataError(source + ": no encoder layers (encoder.layers.0.Wq.weight)");
  const bool moe = t.find("encoder.layers.0.feedForward.w_gate") != nullptr;
  if (moe) {
    c.ff_hidden = t.need("encoder.layers.0.feedForward.experts.0.fc1.weight").size(0);
    c.experts = t.need("encoder.layers.0.feedForward.w_gate").size(1);
  } else {
    c.ff_hidden = t.need("encoder.layers.0.feedForward.W1.weight").size(0);
  }
  c.norm = t.find("encoder.layers.0.addAndNormalization1.norm.weight")
               ? (t.find("encoder.layers.0.addAndNormalization1.norm.running_mean") ? "batch" : "instance")
               : "none";
  const int64_t query_width = t.need("decoder.Wq_last.weight").size(1);
  const int64_t node_features = t.need("encoder.embedding_node.weight").size(1);
  // The optional tensors tell the backbones of this layout apart; a checkpoint of another one is
  // named, so the user can rerun with it.
  const BackboneInfo& info = backbone_info(backbone);
  const bool gate = t.find("decoder.dense_or_moe.weight") != nullptr;
  const bool ffn = t.find("decoder.feed_forward.W1.weight") != nullptr;
  const BackboneInfo* fits = official_backbone_with(OfficialFormat::PomoFamily, moe, gate, ffn);
  const std::string hint = fits ? "; use --backbone " + fits->name : "";
  if (moe != info.mixture_of_experts) {
    throw DataError(source + ": " + (moe ? "a mixture-of-experts" : "a dense") + " checkpoint cannot be a " + backbone +
                    " model (its encoder FFNs are " + (moe ? "MoE" : "dense") + ")" + hint);
  }
  if (gate != info.official_decoder_gate) {
    throw DataError(source + ": not a " + backbone + " checkpoint (" + (gate ? "a" : "no") +
                    " decoder.dense_or_moe.weight, MVMoE-L's decoder gate)" + hint);
  }
  if (ffn != info.official_decoder_ffn) {
    throw DataError(source + ": not a " + backbone + " checkpoint (" + (ffn ? "a" : "no") +
                    " decoder.feed_forward, ReLD's decoder feed-forward)" + hint);
  }
  if (info.official_decoder_ffn) c.idt = t.find("decoder.attr_mapping.weight") != nullptr;
  const int64_t context = query_width - c.embedding;
  if (info.single_task) {
    // A single-task model's widths name its task's feature and context layout.
    const bool tw = node_features == 5;
    if (node_features != 3 && !tw) throw DataError(source + ": embedding_node takes " + std::to_string(node_features) + " features");
    if (context < 1 || context > 4 || (tw && context < 2)) {
      throw DataError(source + ": a query width of " + std::to_string(query_width) + " is no single-task context");
    }
    // The widths fix TW and the number of flags; which of L/O they are is not visible. Take the
    // variant with the most constraints of that width, the user may override model.task.
    Variant v;
    v.tw = tw;
    const int64_t extra = context - 1 - (tw ? 1 : 0);
    v.limit = extra >= 1;
    v.open = extra >= 2;
    c.task = v;
  } else if (node_features != 5 || context != 4) {
    throw DataError(source + ": " + backbone + " takes 5 node features and a 4-wide context, the checkpoint has " +
                    std::to_string(node_features) + " and " + std::to_string(context));
  }
  return c;
}

// RL4CO's RouteFinderPolicy (RF-TE): 5 global and 7 customer features, pre-norm blocks of
// Wqkv/out_proj attention and a SwiGLU FFN (l1, l2, l3), a final norm, the RL4CO decoder over
// [h_current, 3 constraint variables].
ModelConfig infer_routefinder(const NamedTensors& state, const std::string& backbone, int64_t heads, const std::string& source) {
  const TensorLookup t{state, backbone, source};
  ModelConfig c;
  c.protocol = Protocol::RouteFinder;
  c.backbone = backbone;
  c.heads = heads;
  c.embedding = t.need("encoder.init_embedding.project_customers_feats.weight").size(0);
  t.require_width("encoder.init_embedding.project_customers_feats.weight", 1, 7, "customer features");
  t.require_width("encoder.init_embedding.project_global_feats.weight", 1, 5,
                  "global features (RouteFinder's MTPOMO/MVMoE baselines take 2; their checkpoints are not RF-TE)");
  c.encoder_layers = t.count("encoder.layers.", ".attention.Wqkv.weight");
  if (c.encoder_layers == 0) throw DataError(source + ": no encoder layers (encoder.layers.0.attention.Wqkv.weight)");
  if (!t.find("encoder.layers.0.ffn.l3.weight")) {
    throw DataError(source + ": the encoder FFN is not RF-TE's SwiGLU (no encoder.layers.0.ffn.l3.weight)");
  }
  c.ff_hidden = t.need("encoder.layers.0.ffn.l1.weight").size(0);
  // RMSNorm has a weight only; an affine instance norm adds a bias, a batch norm running stats.
  const std::string norm = "encoder.layers.0.norm_attn.normalizer.";
  c.norm = !t.find(norm + "weight") ? "none" : t.find(norm + "running_mean") ? "batch" : t.find(norm + "bias") ? "instance" : "rms";
  if (!t.find("encoder.post_layers_norm.normalizer.weight") && c.norm != "none") {
    throw DataError(source + ": no encoder.post_layers_norm: not RF-TE's pre-norm encoder with a final norm");
  }
  t.require_width("decoder.context_embedding.project_context.weight", 1, c.embedding + 3,
                  "query inputs (the embedding and RF-TE's 3 constraint variables)");
  return c;
}

// CaDA's VRPModel (folder 100/): dual-branch encoder (layers: sparse top-k, layers2: global with
// the prompt token), fusing linears, the prompt MLP, the POMO decoder over 5 constraint
// variables. --from official decodes as the official code does: its glimpse adds the boolean
// mask to the scores (model.attention_mask=feasible_bias).
ModelConfig infer_cada(const NamedTensors& state, const std::string& backbone, int64_t heads, const std::string& source) {
  const TensorLookup t{state, backbone, source};
  ModelConfig c;
  c.protocol = Protocol::RouteFinder;
  c.backbone = backbone;
  c.heads = heads;
  c.embedding = t.need("encoder.embedding_node.weight").size(0);
  t.require_width("encoder.embedding_node.weight", 1, 7, "node features");
  t.require_width("encoder.embedding_depot.weight", 1, 3, "depot features");
  c.encoder_layers = t.count("encoder.layers.", ".Wq.weight");
  if (c.encoder_layers == 0) throw DataError(source + ": no encoder layers (encoder.layers.0.Wq.weight)");
  if (t.count("encoder.layers2.", ".Wq.weight") != c.encoder_layers) {
    throw DataError(source + ": the global branch (encoder.layers2) does not have the sparse branch's " +
                    std::to_string(c.encoder_layers) + " layers");
  }
  if (!t.find("encoder.layers.0.feed_forward.l3.weight")) {
    throw DataError(source + ": the encoder FFN is not CaDA's SwiGLU (no encoder.layers.0.feed_forward.l3.weight)");
  }
  c.ff_hidden = t.need("encoder.layers.0.feed_forward.l1.weight").size(0);
  if (!t.find("encoder.layers.0.normalization_1.norm.weight") || t.find("encoder.layers.0.normalization_1.norm.bias")) {
    throw DataError(source + ": the encoder norm is not CaDA's RMSNorm (a weight, no bias, under normalization_1.norm)");
  }
  if (!t.find("prompt_net.model.0.weight")) throw DataError(source + ": no prompt_net: not a CaDA checkpoint");
  t.require_width("decoder.Wq_last.weight", 1, c.embedding + 5, "query inputs (the embedding and CaDA's 5 constraint variables)");
  c.strategy.mask = AttentionMask::FeasibleBias;
  return c;
}

}  // namespace

ModelConfig infer_official_config(const NamedTensors& state, const std::string& backbone, int64_t heads,
                                  const std::string& source) {
  switch (backbone_info(backbone).official) {
    case OfficialFormat::PomoFamily: return infer_pomo_family(state, backbone, heads, source);
    case OfficialFormat::RouteFinder: return infer_routefinder(state, backbone, heads, source);
    case OfficialFormat::Cada: return infer_cada(state, backbone, heads, source);
    case OfficialFormat::None: break;
  }
  throw ConfigError("--backbone " + backbone + ": no official checkpoint layout is known for it");
}

}  // namespace nco::model
