// nco-eval: optimality-gap tables of a checkpoint (ours or official) on the published datasets,
// computed as the official testers do: x8 augmentation, greedy from every POMO start, best per
// instance, gap = mean of the per-instance gaps.
#include <torch/torch.h>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "apps/app_common.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/strings.h"
#include "envs/dataset.h"
#include "models/checkpoint.h"
#include "train/eval_report.h"
#include "train/evaluator.h"
#include "train/progress.h"
#include "train/run_config.h"

namespace {

using nco::ConfigError;

// A --config may say which model it expects; every model key it sets explicitly must agree with
// the checkpoint, so a table is never labelled with another model's name.
void check_model_agrees(const nco::Config& config, const nco::model::ModelConfig& model, const std::string& checkpoint) {
  std::vector<std::string> clashes;
  for (const auto& assignment : nco::model::model_config_assignments(model)) {
    const auto eq = assignment.find('=');
    const std::string key = assignment.substr(0, eq);
    if (!config.schema().find(key) || config.origin(key) == "default") continue;
    nco::Config probe = config;
    probe.apply_override(assignment);
    if (!config.differences(probe).empty()) {
      clashes.push_back(key + " is " + assignment.substr(eq + 1) + " in the checkpoint (" + config.origin(key) + " says otherwise)");
    }
  }
  if (!clashes.empty()) {
    throw ConfigError(checkpoint + ": the checkpoint does not match the configuration: " + nco::join(clashes, "; "));
  }
}

// "hgs" for hgs_cvrp50_uniform.pkl next to cvrp50_uniform.pkl, "pyvrp" for 100_sol_pyvrp.npz;
// otherwise the file's stem.
std::string solver_name(const std::string& reference, const std::string& data_stem) {
  const std::string file = reference.substr(reference.rfind('/') + 1);
  const std::string stem = file.substr(0, file.rfind('.'));
  if (nco::ends_with(stem, "_" + data_stem) && stem.size() > data_stem.size() + 1) {
    return stem.substr(0, stem.size() - data_stem.size() - 1);
  }
  if (const auto sol = stem.find("_sol_"); sol != std::string::npos) return stem.substr(sol + 5);
  return stem;
}

std::vector<nco::train::DatasetSpec> explicit_datasets(const std::vector<std::string>& data,
                                                        const std::vector<std::string>& references,
                                                        const std::string& variant) {
  if (!references.empty() && references.size() != data.size()) {
    throw ConfigError("give one --reference per --data (" + std::to_string(data.size()) + " --data, " +
                      std::to_string(references.size()) + " --reference; use '--reference none' for a set without one)");
  }
  std::vector<nco::train::DatasetSpec> out;
  for (std::size_t i = 0; i < data.size(); ++i) {
    nco::train::DatasetSpec d;
    d.data = data[i];
    const std::string file = data[i].substr(data[i].rfind('/') + 1);
    d.name = file.substr(0, file.rfind('.'));
    if (!variant.empty()) d.variant = nco::Variant::parse(variant);
    else d.variant = nco::variant_from_path(data[i]);
    if (!references.empty() && references[i] != "none") {
      d.reference = references[i];
      d.ref_name = solver_name(references[i], d.name);
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-eval: optimality gaps of a model on test sets, computed as the official testers do (x8 augmentation, "
               "greedy from every POMO start, best per instance, gap = mean of the per-instance gaps).\n"
               "  nco-eval --checkpoint runs/x/model.pt --suite mvmoe50 data.root=data --out gaps.csv\n"
               "  nco-eval --from official --backbone mvmoe --checkpoint epoch-5000.pt --data cvrp100_uniform.pkl "
               "--reference hgs_cvrp100_uniform.pkl\n"
               "Suites (eval.suite, over data.root):\n" + nco::train::suite_help()};
  nco::app::ConfigArgs config_args;
  nco::app::add_config_options(cli, config_args);
  std::string checkpoint, from, backbone, suite, variant, out, per_instance;
  std::vector<std::string> data, references;
  int64_t heads = 8, num = -1, offset = 0, aug = 8;
  int threads = 0;
  bool describe = false;
  cli.add_option("--checkpoint", checkpoint, "model file: an nco model or training checkpoint, or with --from official an "
                                             "official checkpoint")->required();
  cli.add_option("--from", from, "official: --checkpoint is an official MTPOMO/MVMoE/MVMoE-L/ReLD checkpoint")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--backbone", backbone, "with --from official: mtpomo, mvmoe, mvmoe_light, reld or pomo");
  cli.add_option("--heads", heads, "with --from official: attention heads (the tensors do not determine them)")->default_val(8);
  cli.add_option("--data", data, "an instance file (.pkl, .npz, CVRPLib .vrp, Solomon or ReLD LKH .txt); repeatable")
      ->allow_extra_args(false);
  cli.add_option("--reference", references, "the reference solutions of the --data at the same position (.pkl, .npz, "
                                            ".sol; 'none': no reference); repeatable")->allow_extra_args(false);
  cli.add_option("--variant", variant, "the variant of --data .pkl files whose name does not tell it");
  auto* suite_opt = cli.add_option("--suite", suite, "a named suite (listed above); sets eval.suite");
  auto* num_opt = cli.add_option("--num", num, "instances per file (sets eval.num; -1: all)");
  auto* offset_opt = cli.add_option("--offset", offset, "first instance of every file (sets eval.offset)");
  auto* aug_opt = cli.add_option("--aug", aug, "1 or 8 transforms (sets eval.aug; default 8)");
  auto* threads_opt = cli.add_option("--threads", threads, "intra-op threads, 0 = every core (sets eval.threads)");
  cli.add_option("--out", out, "summary CSV, one row per dataset (written atomically)");
  cli.add_option("--per-instance", per_instance, "per-instance CSV: dataset,index,obj,ref_obj,gap_pct,...");
  cli.add_flag("--describe", describe, "print the model's modules and, last, 'parameters: N'; then exit");

  return nco::app::run(cli, argc, argv, [&] {
    std::vector<std::string> flags;
    if (*suite_opt) flags.push_back("eval.suite=" + suite);
    if (*num_opt) flags.push_back("eval.num=" + std::to_string(num));
    if (*offset_opt) flags.push_back("eval.offset=" + std::to_string(offset));
    if (*aug_opt) flags.push_back("eval.aug=" + std::to_string(aug));
    if (*threads_opt) flags.push_back("eval.threads=" + std::to_string(threads));
    const nco::Config config = nco::app::load_config(config_args, flags);
    if (config_args.dump) {
      std::cout << config.dump();
      return 0;
    }
    const nco::train::EvalConfig eval = nco::train::read_eval_config(config);
    if (!from.empty() && backbone.empty()) throw ConfigError("--from official needs --backbone (mtpomo, mvmoe, mvmoe_light, reld, pomo)");
    if (from.empty() && !backbone.empty()) throw ConfigError("--backbone applies to --from official only");

    const nco::model::LoadedModel m =
        from.empty() ? nco::model::load_model(checkpoint) : nco::model::load_official(checkpoint, backbone, heads);
    check_model_agrees(config, m.config, checkpoint);
    if (describe) {
      std::cout << nco::model::describe(*m.model);
      return 0;
    }

    std::vector<nco::train::DatasetSpec> datasets = explicit_datasets(data, references, variant);
    if (eval.suite) {
      for (auto& d : nco::train::suite_datasets(*eval.suite, eval.data_root)) datasets.push_back(d);
    }
    if (datasets.empty()) throw ConfigError("nothing to evaluate: give --data FILE or --suite NAME");

    nco::app::configure_threads(eval.threads);
    spdlog::set_default_logger(spdlog::stderr_color_mt("nco-eval"));
    spdlog::set_pattern("[%H:%M:%S] %v");
    const std::string strategy = m.config.strategy.name();
    std::vector<nco::train::SummaryRow> rows;
    nco::train::PerInstanceTable instances_table;
    for (const auto& spec : datasets) {
      if (spec.skip_if_missing && !spec.data.empty() && !nco::file_exists(spec.data)) {
        spdlog::warn("skipped {}: {} does not exist (absent from the published copies)", spec.name, spec.data);
        continue;
      }
      const nco::train::LoadedDataset ds = nco::train::load_dataset(spec, m.config.protocol, eval);
      nco::train::Progress progress(ds.instances.batch(), 0);
      const auto result = nco::train::evaluate(*m.model, ds, eval, [&](int64_t done, int64_t total) {
        progress.update(done, spec.name + " " + std::to_string(done) + "/" + std::to_string(total));
      });
      progress.finish();
      nco::train::SummaryRow row;
      row.backbone = m.config.backbone;
      row.strategy = strategy;
      row.checkpoint = checkpoint;
      row.dataset = spec.name;
      row.variant = ds.variant;
      row.size = ds.instances.size();
      row.augment = eval.aug;
      row.ref_name = ds.references ? spec.ref_name : "";
      row.gaps = nco::train::summarize(result.scores);
      row.seconds = result.seconds;
      rows.push_back(row);
      instances_table.add(spec.name, result.scores);
      if (row.gaps.gap_pct) {
        spdlog::info("{}: obj {:.4f}, gap {:.3f}% in {:.1f}s", spec.name, row.gaps.obj, *row.gaps.gap_pct, result.seconds);
      } else {
        spdlog::info("{}: obj {:.4f} (no reference) in {:.1f}s", spec.name, row.gaps.obj, result.seconds);
      }
      // Write as we go, so a long suite interrupted half-way keeps what it finished.
      if (!out.empty()) nco::train::summary_table(rows).write(out);
      if (!per_instance.empty()) instances_table.write(per_instance);
    }
    if (rows.empty()) throw nco::DataError("none of the datasets exists under " + eval.data_root);
    std::cout << nco::train::format_summary(rows);
    std::printf("%s %s (%s), %s, peak memory %.0f MiB\n", m.config.backbone.c_str(), strategy.c_str(), checkpoint.c_str(),
                eval.aug == 8 ? "x8 augmentation" : "no augmentation", nco::peak_rss_bytes() / (1024.0 * 1024.0));
    return 0;
  });
}
