// nco-analyze: what the decoder's query strategy does, measured.
//   similarity  the paper's Gaussian similarity between the state embedding and the node
//               embeddings along each model's tour: heatmaps (PNG + CSV) and a summary table
//   masks       how many of the unvisited customers the feasibility mask hides per step (what
//               PRE's attention loses and FGE's keeps), along reference or model tours
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "apps/app_common.h"
#include "core/error.h"
#include "core/strings.h"
#include "problem/dataset.h"
#include "models/checkpoint.h"
#include "analysis/analyze_run.h"
#include "eval/eval_run.h"
#include "runtime/thread_layout.h"

namespace {

using nco::ConfigError;

// The dataset, model and instance options both subcommands share.
struct Inputs {
  nco::app::ConfigArgs config;
  std::vector<std::string> checkpoints, labels, data, references;
  std::string from, backbone, suite, variant;
  int64_t heads = 8, offset = 0;
  int threads = 0;
  CLI::Option* suite_opt = nullptr;
  CLI::Option* offset_opt = nullptr;
  CLI::Option* threads_opt = nullptr;
};

void add_inputs(CLI::App& app, Inputs& in, bool references) {
  nco::app::add_config_options(app, in.config);
  app.add_option("--checkpoint", in.checkpoints, "a model: an nco model or training checkpoint, or with --from official an official "
                                                 "checkpoint; repeatable (one panel / row each)")
      ->allow_extra_args(false);
  app.add_option("--label", in.labels, "the name of each --checkpoint in files and tables (default: backbone-strategy)")
      ->allow_extra_args(false);
  app.add_option("--from", in.from, "official: the checkpoints are official ones of --backbone")->check(CLI::IsMember({"official"}));
  app.add_option("--backbone", in.backbone, "with --from official: " + nco::join(nco::model::official_backbone_names(), ", "));
  app.add_option("--heads", in.heads, "with --from official: attention heads")->default_val(8);
  app.add_option("--data", in.data, "an instance file (.pkl, .npz, CVRPLib .vrp, Solomon or ReLD LKH .txt); repeatable")
      ->allow_extra_args(false);
  if (references) {
    app.add_option("--reference", in.references, "the reference solutions of the --data at the same position ('none': none); "
                                                 "repeatable")
        ->allow_extra_args(false);
  }
  app.add_option("--variant", in.variant, "the variant of --data .pkl files whose name does not tell it");
  in.suite_opt = app.add_option("--suite", in.suite, "a named suite of nco-eval (sets eval.suite; data.root=DIR says where)");
  in.offset_opt = app.add_option("--offset", in.offset, "first instance of every file (sets eval.offset)");
  in.threads_opt = app.add_option("--threads", in.threads, "cores: chunks decode on this many single-threaded workers, 0 = every "
                                                           "core (sets eval.threads)");
}

// The eval config of the inputs: files and overrides, then `flags`, then the inputs' own flags.
nco::train::EvalConfig eval_config(const Inputs& in, std::vector<std::string> flags = {}) {
  if (*in.suite_opt) flags.push_back("eval.suite=" + in.suite);
  if (*in.offset_opt) flags.push_back("eval.offset=" + std::to_string(in.offset));
  if (*in.threads_opt) flags.push_back("eval.threads=" + std::to_string(in.threads));
  return nco::train::read_eval_config(nco::app::load_config(in.config, flags));
}

std::vector<nco::train::StudiedModel> load_models(const Inputs& in) {
  if (!in.from.empty() && in.backbone.empty()) throw ConfigError("--from official needs --backbone");
  if (in.from.empty() && !in.backbone.empty()) throw ConfigError("--backbone applies to --from official only");
  std::vector<nco::model::LoadedModel> loaded;
  std::vector<nco::model::ModelConfig> configs;
  for (const auto& path : in.checkpoints) {
    loaded.push_back(in.from.empty() ? nco::model::load_model(path) : nco::model::load_official(path, in.backbone, in.heads));
    configs.push_back(loaded.back().config);
  }
  const auto labels = nco::train::model_labels(configs, in.labels);
  std::vector<nco::train::StudiedModel> out;
  for (std::size_t i = 0; i < loaded.size(); ++i) out.push_back({labels[i], in.checkpoints[i], loaded[i]});
  return out;
}

void start_logging() {
  nco::train::use_single_threaded_kernels();  // eval.threads workers decode the chunks
  spdlog::set_default_logger(spdlog::stderr_color_mt("nco-analyze"));
  spdlog::set_pattern("[%H:%M:%S] %v");
}

// similarity: the Gaussian similarity between the decoder's state and the node embeddings.
struct SimilarityCommand {
  Inputs in;
  double gamma = 2e-3;
  int64_t index = 0, start = -1, num = 0, batch = 32;
  bool no_heatmap = false;
  std::string out;
  CLI::App* app = nullptr;

  void add_to(CLI::App& cli) {
    app = cli.add_subcommand(
        "similarity",
        "The paper's Gaussian similarity S(h_C^t, h_i) = exp(-gamma ||h_C^t - h_i||^2) between the decoder's state embedding h_C^t and "
        "each node embedding h_i, along each model's greedy tour (no augmentation; the best POMO start, or --start). h_C^t is the "
        "vector the pointer scores the nodes with: the combined glimpse heads after the strategy's context module, CARM's "
        "residual, and ReLD's identity mapping and feed-forward; h_i is the encoder's output for node i. Writes, per dataset, "
        "DIR/<dataset>/heatmap.png (one panel per model, both axes the customers in that model's tour order, visited entries "
        "white, depot returns dropped; row 0 is empty: the POMO start is forced), similarity_<model>.csv (the matrix) and "
        "tours.csv; with --num, DIR/similarity_summary.csv/.md: per model and dataset, the mean over instances (± std) of the "
        "per-step mean S to the unvisited customers, to the chosen one, its rank among the unvisited, and S to the feasible "
        "and to the hidden (unvisited infeasible) customers.");
    add_inputs(*app, in, true);
    app->add_option("--gamma", gamma, "gamma of the Gaussian similarity")->default_val(2e-3)->check(CLI::PositiveNumber);
    app->add_option("--index", index, "the heatmap's instance (counted from --offset)")->default_val(0)->check(CLI::NonNegativeNumber);
    app->add_option("--start", start, "follow this POMO start (0-based) instead of the best tour")->default_val(-1);
    app->add_option("--num", num, "instances of the summary per dataset (0: heatmaps only)")->default_val(0)->check(CLI::NonNegativeNumber);
    app->add_option("--batch", batch, "instances decoded together for the summary")->default_val(32)->check(CLI::PositiveNumber);
    app->add_flag("--no-heatmap", no_heatmap, "the summary only");
    app->add_option("--out", out, "output folder")->required();
  }

  int run() const {
    nco::train::SimilarityJob job;
    job.eval = eval_config(in);
    job.models = load_models(in);
    if (job.models.empty()) throw ConfigError("similarity: give at least one --checkpoint");
    job.datasets = nco::train::evaluation_datasets(job.eval, in.data, in.references, in.variant);
    job.gamma = gamma;
    job.index = index;
    job.start = start;
    job.summary_num = num;
    job.batch = batch;
    job.heatmaps = !no_heatmap;
    job.out_dir = out;
    if (no_heatmap && num == 0) throw ConfigError("--no-heatmap without --num leaves nothing to do");
    start_logging();
    const auto rows = nco::train::run_similarity(job);
    if (!rows.empty()) std::cout << nco::train::similarity_summary_markdown(rows);
    return 0;
  }
};

// masks: how many unvisited customers the feasibility mask hides along tours.
struct MasksCommand {
  Inputs in;
  std::string out, protocol;
  int64_t num = -1;
  bool no_reference = false;
  CLI::App* app = nullptr;

  void add_to(CLI::App& cli) {
    app = cli.add_subcommand(
        "masks",
        "How much PRE hides: along tours, at every state with an unvisited customer, the share of the unvisited customers that "
        "the feasibility mask rules out (the nodes FGE's attention sees and PRE's does not), mean over the states of a tour, then "
        "over instances, overall and per env rule. The tours are the reference solutions (--reference, or a suite's) and the "
        "greedy best-start tours of each --checkpoint. Writes DIR/masks.csv and masks.md; prints the table.");
    add_inputs(*app, in, true);
    app->add_option("--num", num, "instances per file (sets eval.num; -1: all)")->default_val(-1);
    app->add_option("--protocol", protocol, "mvmoe or routefinder, without a model; default: .pkl -> mvmoe, .npz -> routefinder");
    app->add_flag("--no-reference", no_reference, "study the models' tours only");
    app->add_option("--out", out, "output folder (default: print only)");
  }

  int run() const {
    nco::train::MaskJob job;
    // --num is always given to the config (its default -1, every instance, differs from eval.num's).
    job.eval = eval_config(in, {"eval.num=" + std::to_string(num)});
    job.models = load_models(in);
    job.datasets = nco::train::evaluation_datasets(job.eval, in.data, in.references, in.variant);
    job.reference_tours = !no_reference;
    if (!protocol.empty()) {
      job.protocol = nco::parse_protocol(protocol);
    } else if (!in.data.empty() && nco::ends_with(in.data.front(), ".npz")) {
      job.protocol = nco::Protocol::RouteFinder;
    }
    job.out_dir = out;
    start_logging();
    std::cout << nco::train::mask_summary_markdown(nco::train::run_masks(job));
    return 0;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"nco-analyze: what a decoder query strategy does, measured.\n"
               "  nco-analyze similarity --checkpoint pre.pt --checkpoint fge.pt --data cvrp50_uniform.pkl --num 100 --out a/\n"
               "  nco-analyze masks --data vrptw50_uniform.pkl --reference hgs_vrptw50_uniform.pkl --out a/"};
  cli.require_subcommand(1);
  SimilarityCommand similarity;
  MasksCommand masks;
  similarity.add_to(cli);
  masks.add_to(cli);
  return nco::app::run(cli, argc, argv, [&] { return similarity.app->parsed() ? similarity.run() : masks.run(); });
}
