// nco-eval: optimality-gap tables of a checkpoint (ours or official) on the published datasets,
// computed as the official testers do: x8 augmentation, greedy from every POMO start, best per
// instance, gap = mean of the per-instance gaps.
#include <torch/types.h>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <functional>
#include <iostream>

#include "apps/app_common.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/memory.h"
#include "core/strings.h"
#include "problem/dataset.h"
#include "problem/instance_files.h"
#include "models/checkpoint.h"
#include "solver/method.h"
#include "runtime/distributed.h"
#include "config/eval_report.h"
#include "eval/eval_run.h"
#include "runtime/launcher.h"
#include "config/run_config.h"
#include "config/search_method.h"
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

/// The command line: each flag that sets an eval.* key remembers whether it was given, so that
/// only given flags override the configuration.
struct Args {
  nco::app::ConfigArgs config;
  std::string checkpoint, from, backbone, suite, variant, out, per_instance, list_suite, decode, improve_method, search;
  std::vector<std::string> data, references;
  int64_t heads = 8, num = -1, offset = 0, aug = 8, samples = 16, improve_iterations = 0, beam = 4, expansion = 4,
          search_iterations = 200;
  double search_seconds = 0.0;
  double temperature = 1.0, improve_seconds = 0.0;
  int threads = 0, nproc = 1;
  bool describe = false;
  CLI::Option* checkpoint_opt = nullptr;
  std::vector<std::pair<CLI::Option*, std::function<std::string()>>> key_flags;  ///< flag, its key=value
};

void add_options(CLI::App& cli, Args& a) {
  nco::app::add_config_options(cli, a.config);
  auto key_flag = [&](CLI::Option* opt, std::function<std::string()> assignment) {
    a.key_flags.emplace_back(opt, std::move(assignment));
    return opt;
  };
  a.checkpoint_opt = cli.add_option("--checkpoint", a.checkpoint, "model file: an nco model or training checkpoint, or with "
                                                                  "--from official an official checkpoint (required)");
  cli.add_option("--from", a.from, "official: --checkpoint is an official checkpoint of --backbone (MTPOMO/MVMoE/MVMoE-L/ReLD, RF-TE plain or Lightning, CaDA)")
      ->check(CLI::IsMember({"official"}));
  cli.add_option("--backbone", a.backbone, "with --from official: " + nco::join(nco::model::official_backbone_names(), ", "));
  cli.add_option("--heads", a.heads, "with --from official: attention heads (the tensors do not determine them)")->default_val(8);
  cli.add_option("--data", a.data, "an instance file (" + nco::instance_formats() + "); repeatable")->allow_extra_args(false);
  cli.add_option("--reference", a.references, "the reference solutions of the --data at the same position (.pkl, .npz, "
                                              ".sol; 'none': no reference); repeatable")->allow_extra_args(false);
  cli.add_option("--variant", a.variant, "the variant of --data .pkl files whose name does not tell it");
  key_flag(cli.add_option("--suite", a.suite, "a named suite (listed above); sets eval.suite"), [&a] { return "eval.suite=" + a.suite; });
  key_flag(cli.add_option("--num", a.num, "instances per file (sets eval.num; -1: all)"),
           [&a] { return "eval.num=" + std::to_string(a.num); });
  key_flag(cli.add_option("--offset", a.offset, "first instance of every file (sets eval.offset)"),
           [&a] { return "eval.offset=" + std::to_string(a.offset); });
  key_flag(cli.add_option("--aug", a.aug, "1 or 8 transforms (sets eval.aug; default 8)"),
           [&a] { return "eval.aug=" + std::to_string(a.aug); });
  key_flag(cli.add_option("--threads", a.threads, "cores: chunks decode on this many single-threaded workers, 0 = every core (sets eval.threads)"),
           [&a] { return "eval.threads=" + std::to_string(a.threads); });
  key_flag(cli.add_option("--decode", a.decode, "greedy (one tour from every POMO start) or sampling (--samples "
                                                "tours from every start, best kept); sets eval.decode")
               ->check(CLI::IsMember({"greedy", "sampling"})),
           [&a] { return "eval.decode=" + a.decode; });
  key_flag(cli.add_option("--samples", a.samples, "sampled rollouts per instance and transform (sets eval.samples; default 16)"),
           [&a] { return "eval.samples=" + std::to_string(a.samples); });
  key_flag(cli.add_option("--temperature", a.temperature, "sampling temperature (sets eval.temperature; default 1)"),
           [&a] { return "eval.temperature=" + nco::format_double(a.temperature); });
  key_flag(cli.add_option("--improve", a.improve_seconds,
                          "seconds of nco's classical solver (nco-solve's, see --improve-method) from each "
                          "instance's best tour; adds obj_improved and gap_improved_pct (sets eval.improve.seconds)"),
           [&a] { return "eval.improve.seconds=" + nco::format_double(a.improve_seconds); });
  key_flag(cli.add_option("--improve-iterations", a.improve_iterations,
                          "the same with a deterministic iteration budget (sets eval.improve.iterations)"),
           [&a] { return "eval.improve.iterations=" + std::to_string(a.improve_iterations); });
  key_flag(cli.add_option("--improve-method", a.improve_method,
                          nco::solver::method_help("the classical solver's method (sets eval.improve.method; default auto):"))
               ->check(CLI::IsMember(nco::solver::method_names())),
           [&a] { return "eval.improve.method=" + a.improve_method; });
  key_flag(cli.add_option("--search", a.search,
                          "test-time search from the model: " + nco::join(nco::train::search_method_names(), ", ") +
                              " (sets eval.search.method; --list-keys explains each); the CSVs then keep the greedy "
                              "decoding's obj_greedy and gap_greedy_pct beside the searched obj and gap_pct")
               ->check(CLI::IsMember(nco::train::search_method_names())),
           [&a] { return "eval.search.method=" + a.search; });
  key_flag(cli.add_option("--search-iterations", a.search_iterations,
                          "eas-emb, eas-lay: sampled iterations per instance (published: 200); sgbs-eas: loops of one "
                          "EAS iteration and one SGBS (default 28) (sets eval.search.iterations)"),
           [&a] { return "eval.search.iterations=" + std::to_string(a.search_iterations); });
  key_flag(cli.add_option("--search-seconds", a.search_seconds,
                          "eas-*, sgbs-eas: time budget per instance in seconds of one core; with --search-iterations, "
                          "whichever ends first (sets eval.search.seconds)"),
           [&a] { return "eval.search.seconds=" + nco::format_double(a.search_seconds); });
  key_flag(cli.add_option("--beam", a.beam, "sgbs, sgbs-eas: beam width beta (sets eval.search.beam; default 4)"),
           [&a] { return "eval.search.beam=" + std::to_string(a.beam); });
  key_flag(cli.add_option("--expansion", a.expansion, "sgbs, sgbs-eas: children per beam node gamma (sets eval.search.expansion; default 4)"),
           [&a] { return "eval.search.expansion=" + std::to_string(a.expansion); });
  cli.add_option("--out", a.out, "summary CSV, one row per dataset (written atomically)");
  cli.add_option("--per-instance", a.per_instance, "per-instance CSV: dataset,index,obj,ref_obj,gap_pct,...");
  cli.add_flag("--describe", a.describe, "print the model's modules and, last, 'parameters: N'; then exit");
  cli.add_option("--list-datasets", a.list_suite, "print the datasets of a suite under data.root, one per line (name, variant, "
                                                  "generated size or 0, capacity, data file, reference file; '-' = none) and "
                                                  "exit; --checkpoint is then not needed");
  cli.add_option("--nproc", a.nproc, "processes on this machine, each decoding a share of every dataset (rank 0 writes the "
                                     "same CSVs as one process); across machines set RANK, WORLD_SIZE, MASTER_ADDR, "
                                     "MASTER_PORT instead")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
}

void list_datasets(const std::string& suite, const std::string& data_root) {
  for (const auto& d : nco::train::suite_datasets(suite, data_root)) {
    auto or_dash = [](const std::string& s) { return s.empty() ? std::string("-") : s; };
    std::cout << d.name << "\t" << (d.variant ? d.variant->name() : "-") << "\t" << d.generated_size << "\t"
              << d.generated_capacity << "\t" << or_dash(d.data) << "\t" << or_dash(d.reference) << "\n";
  }
}

nco::model::LoadedModel load_checked_model(const Args& a, const nco::Config& config) {
  if (!*a.checkpoint_opt) throw ConfigError("--checkpoint is required");
  if (!a.from.empty() && a.backbone.empty()) {
    throw ConfigError("--from official needs --backbone (" + nco::join(nco::model::official_backbone_names(), ", ") + ")");
  }
  if (a.from.empty() && !a.backbone.empty()) throw ConfigError("--backbone applies to --from official only");
  nco::model::LoadedModel m =
      a.from.empty() ? nco::model::load_model(a.checkpoint) : nco::model::load_official(a.checkpoint, a.backbone, a.heads);
  check_model_agrees(config, m.config, a.checkpoint);
  return m;
}

/// Evaluates every dataset (rank 0 of a distributed run writes the CSVs and the summary).
int evaluate(const Args& a, const nco::model::LoadedModel& m, const std::vector<nco::train::DatasetSpec>& datasets,
             const nco::train::EvalConfig& eval, const nco::train::DistributedOptions& dist) {
  std::unique_ptr<nco::train::Communicator> communicator;
  if (dist.world > 1) communicator = std::make_unique<nco::train::Communicator>(dist);
  const bool writer = dist.rank == 0;
  nco::train::use_single_threaded_kernels();  // eval.threads workers decode the chunks
  spdlog::set_default_logger(spdlog::stderr_color_mt("nco-eval"));
  spdlog::set_pattern("[%H:%M:%S] %v");
  if (!writer) spdlog::set_level(spdlog::level::warn);
  const auto rows = nco::train::evaluate_datasets(m, a.checkpoint, datasets, eval,
                                                  writer ? nco::train::EvalOutputs{a.out, a.per_instance} : nco::train::EvalOutputs{},
                                                  communicator.get());
  if (!writer) return 0;
  const std::string strategy = m.config.strategy.name();
  std::cout << nco::train::format_summary(rows);
  std::printf("%s %s (%s), %s, peak memory %.0f MiB\n", m.config.backbone.c_str(), strategy.c_str(), a.checkpoint.c_str(),
              eval.aug == 8 ? "x8 augmentation" : "no augmentation", nco::peak_rss_bytes() / (1024.0 * 1024.0));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-eval: optimality gaps of a model on test sets, computed as the official testers do (x8 augmentation, "
               "greedy from every POMO start, best per instance, gap = mean of the per-instance gaps).\n"
               "  nco-eval --checkpoint runs/x/model.pt --suite mvmoe50 data.root=data --out gaps.csv\n"
               "  nco-eval --from official --backbone mvmoe --checkpoint epoch-5000.pt --data cvrp100_uniform.pkl "
               "--reference hgs_cvrp100_uniform.pkl\n"
               "Suites (eval.suite, over data.root):\n" + nco::train::suite_help()};
  Args a;
  add_options(cli, a);
  return nco::app::run(cli, argc, argv, [&] {
    std::vector<std::string> flags;
    for (const auto& [opt, assignment] : a.key_flags) {
      if (*opt) flags.push_back(assignment());
    }
    const nco::Config config = nco::app::load_config(a.config, flags);
    if (a.config.dump) {
      std::cout << config.dump();
      return 0;
    }
    const nco::train::EvalConfig eval = nco::train::read_eval_config(config);
    if (!a.list_suite.empty()) {
      list_datasets(a.list_suite, eval.data_root);
      return 0;
    }
    const nco::model::LoadedModel m = load_checked_model(a, config);
    if (a.describe) {
      std::cout << nco::model::describe(*m.model);
      return 0;
    }
    // The datasets are checked before any worker starts.
    const auto datasets = nco::train::evaluation_datasets(eval, a.data, a.references, a.variant);
    const nco::train::DistributedOptions dist = nco::train::distributed_from_environment();
    if (a.nproc > 1) {
      if (dist.world > 1) throw ConfigError("--nproc: this process is already rank " + std::to_string(dist.rank) + " of a launched run");
      return nco::train::launch_local_workers(a.nproc, nco::train::worker_arguments(argc, argv));
    }
    return evaluate(a, m, datasets, eval, dist);
  });
}
