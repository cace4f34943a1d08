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
#include "problem/dataset.h"
#include "models/checkpoint.h"
#include "solver/method.h"
#include "runtime/distributed.h"
#include "config/eval_report.h"
#include "eval/eval_run.h"
#include "runtime/launcher.h"
#include "config/run_config.h"
#include "runtime/thread_layout.h"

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
  auto* checkpoint_opt = cli.add_option("--checkpoint", checkpoint, "model file: an nco model or training checkpoint, or with "
                                                                    "--from official an official checkpoint (required)");
  cli.add_option("--from", from, "official: --checkpoint is an official checkpoint of --backbone (MTPOMO/MVMoE/MVMoE-L/ReLD, RF-TE plain or Lightning, CaDA)")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--backbone", backbone, "with --from official: " + nco::join(nco::model::official_backbone_names(), ", "));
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
  auto* threads_opt = cli.add_option("--threads", threads, "cores: chunks decode on this many single-threaded workers, 0 = every core (sets eval.threads)");
  std::string decode;
  int64_t samples = 16, improve_iterations = 0;
  double temperature = 1.0, improve_seconds = 0.0;
  auto* decode_opt = cli.add_option("--decode", decode, "greedy (one tour from every POMO start) or sampling (--samples "
                                                        "tours from every start, best kept); sets eval.decode")
                         ->check(CLI::IsMember({"greedy", "sampling"}));
  auto* samples_opt = cli.add_option("--samples", samples, "sampled rollouts per instance and transform (sets eval.samples; default 16)");
  auto* temperature_opt = cli.add_option("--temperature", temperature, "sampling temperature (sets eval.temperature; default 1)");
  auto* improve_opt = cli.add_option("--improve", improve_seconds,
                                     "seconds of nco's classical solver (nco-solve's, see --improve-method) from each "
                                     "instance's best tour; adds obj_improved and gap_improved_pct (sets eval.improve.seconds)");
  auto* improve_iterations_opt = cli.add_option("--improve-iterations", improve_iterations,
                                                "the same with a deterministic iteration budget (sets eval.improve.iterations)");
  std::string improve_method;
  auto* improve_method_opt = cli.add_option("--improve-method", improve_method,
                                            "the classical solver's method (sets eval.improve.method; default auto: HGS for "
                                            "CVRP, SISR for every other variant)")
                                 ->check(CLI::IsMember(nco::solver::method_names()));
  cli.add_option("--out", out, "summary CSV, one row per dataset (written atomically)");
  cli.add_option("--per-instance", per_instance, "per-instance CSV: dataset,index,obj,ref_obj,gap_pct,...");
  cli.add_flag("--describe", describe, "print the model's modules and, last, 'parameters: N'; then exit");
  std::string list_suite;
  cli.add_option("--list-datasets", list_suite, "print the datasets of a suite under data.root, one per line (name, variant, "
                                                "generated size or 0, capacity, data file, reference file; '-' = none) and "
                                                "exit; --checkpoint is then not needed");
  int nproc = 1;
  cli.add_option("--nproc", nproc, "processes on this machine, each decoding a share of every dataset (rank 0 writes the "
                                   "same CSVs as one process); across machines set RANK, WORLD_SIZE, MASTER_ADDR, "
                                   "MASTER_PORT instead")
      ->default_val(1)
      ->check(CLI::PositiveNumber);

  return nco::app::run(cli, argc, argv, [&] {
    std::vector<std::string> flags;
    if (*suite_opt) flags.push_back("eval.suite=" + suite);
    if (*num_opt) flags.push_back("eval.num=" + std::to_string(num));
    if (*offset_opt) flags.push_back("eval.offset=" + std::to_string(offset));
    if (*aug_opt) flags.push_back("eval.aug=" + std::to_string(aug));
    if (*threads_opt) flags.push_back("eval.threads=" + std::to_string(threads));
    if (*decode_opt) flags.push_back("eval.decode=" + decode);
    if (*samples_opt) flags.push_back("eval.samples=" + std::to_string(samples));
    if (*temperature_opt) flags.push_back("eval.temperature=" + nco::format_double(temperature));
    if (*improve_opt) flags.push_back("eval.improve.seconds=" + nco::format_double(improve_seconds));
    if (*improve_iterations_opt) flags.push_back("eval.improve.iterations=" + std::to_string(improve_iterations));
    if (*improve_method_opt) flags.push_back("eval.improve.method=" + improve_method);
    const nco::Config config = nco::app::load_config(config_args, flags);
    if (config_args.dump) {
      std::cout << config.dump();
      return 0;
    }
    const nco::train::EvalConfig eval = nco::train::read_eval_config(config);
    if (!list_suite.empty()) {
      for (const auto& d : nco::train::suite_datasets(list_suite, eval.data_root)) {
        auto or_dash = [](const std::string& s) { return s.empty() ? std::string("-") : s; };
        std::cout << d.name << "\t" << (d.variant ? d.variant->name() : "-") << "\t" << d.generated_size << "\t"
                  << d.generated_capacity << "\t" << or_dash(d.data) << "\t" << or_dash(d.reference) << "\n";
      }
      return 0;
    }
    if (!*checkpoint_opt) throw ConfigError("--checkpoint is required");
    if (!from.empty() && backbone.empty()) throw ConfigError("--from official needs --backbone (" + nco::join(nco::model::official_backbone_names(), ", ") + ")");
    if (from.empty() && !backbone.empty()) throw ConfigError("--backbone applies to --from official only");

    const nco::model::LoadedModel m =
        from.empty() ? nco::model::load_model(checkpoint) : nco::model::load_official(checkpoint, backbone, heads);
    check_model_agrees(config, m.config, checkpoint);
    if (describe) {
      std::cout << nco::model::describe(*m.model);
      return 0;
    }

    const auto datasets = nco::train::evaluation_datasets(eval, data, references, variant);
    const nco::train::DistributedOptions dist = nco::train::distributed_from_environment();
    if (nproc > 1) {
      if (dist.world > 1) throw ConfigError("--nproc: this process is already rank " + std::to_string(dist.rank) + " of a launched run");
      return nco::train::launch_local_workers(nproc, nco::train::worker_arguments(argc, argv));
    }
    std::unique_ptr<nco::train::Communicator> communicator;
    if (dist.world > 1) communicator = std::make_unique<nco::train::Communicator>(dist);
    const bool writer = dist.rank == 0;
    nco::train::use_single_threaded_kernels();  // eval.threads workers decode the chunks
    spdlog::set_default_logger(spdlog::stderr_color_mt("nco-eval"));
    spdlog::set_pattern("[%H:%M:%S] %v");
    if (!writer) spdlog::set_level(spdlog::level::warn);
    const auto rows = nco::train::evaluate_datasets(m, checkpoint, datasets, eval,
                                                    writer ? nco::train::EvalOutputs{out, per_instance} : nco::train::EvalOutputs{},
                                                    communicator.get());
    if (!writer) return 0;
    const std::string strategy = m.config.strategy.name();
    std::cout << nco::train::format_summary(rows);
    std::printf("%s %s (%s), %s, peak memory %.0f MiB\n", m.config.backbone.c_str(), strategy.c_str(), checkpoint.c_str(),
                eval.aug == 8 ? "x8 augmentation" : "no augmentation", nco::peak_rss_bytes() / (1024.0 * 1024.0));
    return 0;
  });
}
