// nco-import: converts between official checkpoints (MTPOMO, MVMoE, MVMoE-L, ReLD, RF-TE, CaDA)
// and nco model files, and describes either.
#include <torch/types.h>

#include <iostream>

#include "apps/app_common.h"
#include "core/error.h"
#include "core/strings.h"
#include "models/checkpoint.h"

namespace {

std::string summary(const nco::model::ModelConfig& c, int64_t parameters) {
  std::string s = c.backbone + " (" + std::to_string(parameters) + " parameters: d=" + std::to_string(c.embedding) + ", " +
                  std::to_string(c.encoder_layers) + " encoder layers, " + std::to_string(c.heads) + " heads, FFN " +
                  std::to_string(c.ff_hidden);
  if (nco::model::backbone_info(c.backbone).mixture_of_experts) s += ", " + std::to_string(c.experts) + " experts";
  if (c.task) s += ", task " + c.task->name();
  return s + ", attention " + nco::model::attention_mask_name(c.strategy.mask) + ", context " + c.strategy.context + ")";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-import: convert official checkpoints to nco model files and back, or describe a model.\n"
               "  nco-import --from official --backbone mtpomo --checkpoint epoch-5000.pt --out mtpomo.pt\n"
               "  nco-import --to official --checkpoint mtpomo.pt --out epoch-5000.pt\n"
               "  nco-import --describe --checkpoint mtpomo.pt"};
  std::string from, to, backbone, checkpoint, out, problem = "Train_ALL";
  int64_t heads = 8, epoch = 0;
  bool describe = false;
  cli.add_option("--from", from, "read an official checkpoint (the architecture is inferred from its tensors)")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--to", to, "write the backbone's official layout under the official names: {'epoch', 'problem', "
                             "'model_state_dict'} (POMO family, CaDA) or RL4CO's plain policy state dict (RF-TE)")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--backbone", backbone, "with --from official: " + nco::join(nco::model::official_backbone_names(), ", "));
  cli.add_option("--heads", heads, "with --from official: attention heads (the tensors do not determine them)")->default_val(8);
  cli.add_option("--checkpoint", checkpoint, "the input file")->required();
  cli.add_option("--out", out, "the output file (written atomically)");
  cli.add_option("--problem", problem, "with --to official: the 'problem' entry the official Tester reads")->default_val("Train_ALL");
  cli.add_option("--epoch", epoch, "with --to official: the 'epoch' entry")->default_val(0);
  cli.add_flag("--describe", describe, "print the model's modules and, last, 'parameters: N'; then exit");

  return nco::app::run(cli, argc, argv, [&] {
    if (!from.empty() && !to.empty()) throw nco::ConfigError("--from and --to exclude each other");
    if (!from.empty() && backbone.empty()) throw nco::ConfigError("--from official needs --backbone (" + nco::join(nco::model::official_backbone_names(), ", ") + ")");
    if (from.empty() && !backbone.empty()) throw nco::ConfigError("--backbone applies to --from official only");
    const nco::model::LoadedModel m =
        from.empty() ? nco::model::load_model(checkpoint) : nco::model::load_official(checkpoint, backbone, heads);
    const int64_t parameters = nco::model::parameter_count(*m.model);
    if (describe) {
      std::cout << nco::model::describe(*m.model);
      return 0;
    }
    if (out.empty()) throw nco::ConfigError("--out is required (unless --describe)");
    if (to == "official") {
      if (m.config.strategy.context != nco::model::QueryStrategy::original().context) {
        throw nco::ConfigError("a model with the " + m.config.strategy.context +
                               " context module has parameters the official classes do not (they know only the "
                               "original query); it cannot be written in the official layout");
      }
      // The official code decodes with its own glimpse mask: PRE, or for CaDA the mask added as a bias.
      const bool cada = nco::model::backbone_info(m.config.backbone).official == nco::model::OfficialFormat::Cada;
      const auto official_mask = cada ? nco::model::AttentionMask::FeasibleBias : nco::model::AttentionMask::Feasible;
      if (m.config.strategy.mask != official_mask) {
        std::cerr << "warning: this model was built with the " << nco::model::attention_mask_name(m.config.strategy.mask)
                  << " attention mask; the official code decodes with " << nco::model::attention_mask_name(official_mask) << "\n";
      }
      if (const std::string why = nco::model::official_shape_mismatch(m.config); !why.empty()) throw nco::ConfigError(why);
      nco::model::save_official(out, *m.model, epoch, problem);
      std::cout << "exported " << summary(m.config, parameters) << " from " << checkpoint << " to " << out
                << " in the official layout\n";
    } else {
      nco::model::save_model(out, *m.model, m.config);
      std::cout << (from.empty() ? "copied " : "imported ") << summary(m.config, parameters) << " from " << checkpoint
                << " to " << out << "\n";
    }
    return 0;
  });
}
