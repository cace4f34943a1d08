#include "train/trainer.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/optim/optimizer.h>
#include <torch/serialize.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <csignal>
#include <cmath>
#include <map>
#include <sstream>
#include <thread>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sha256.h"
#include "core/strings.h"
#include "problem/dataset.h"
#include "problem/env_config.h"
#include "envs/generator.h"
#include "models/fast_decoder.h"
#include "io/torch_archive.h"
#include "models/checkpoint.h"
#include "models/policy.h"
#include "eval/evaluator.h"
#include "runtime/metrics.h"
#include "runtime/progress.h"
#include "train/reward_normalizer.h"
#include "runtime/signals.h"
#include "config/train_config.h"
#include "runtime/distributed.h"
#include "runtime/thread_layout.h"
#include "train/train_step.h"
#include "train/training_checkpoint.h"

namespace nco::train {

namespace {

using Clock = std::chrono::steady_clock;
namespace pk = io::pickle;

int64_t stop_after_steps = 0;  // tests only

const std::vector<std::string> kMetricsHeader{"epoch", "step", "variant", "mean_reward", "best_reward", "loss",
                                              "aux_loss", "lr", "grad_norm", "instances_per_s", "elapsed_s"};
const std::vector<std::string> kValidationHeader{"epoch", "step", "dataset", "variant", "instances", "augment", "mean_cost",
                                                 "gap_pct"};

std::string num(double v) { return format_double(v); }

class Run {
 public:
  Run(const Config& config, const RunDirectory& dir, bool resume, Communicator* communicator)
      : config_(config), dir_(dir), resume_(resume), comm_(communicator), gen_(at::make_generator<at::CPUGeneratorImpl>(0)) {}

  TrainResult go();

 private:
  void setup();
  void build_validation();
  void restore();
  void train_batch(int64_t batch_size);
  void log_interval();
  void validate(int64_t epoch);
  void save_checkpoint(const std::string& path);
  void set_lr_for_epoch(int64_t epoch);
  double current_lr() const;

  /// Whether this process writes the run directory (rank 0, or the only process).
  bool writer() const { return !comm_ || comm_->rank() == 0; }
  /// A stop signal any rank received, so that every rank stops at the same step.
  int agreed_stop_signal(int local) const;

  const Config& config_;
  RunDirectory dir_;
  bool resume_;
  Communicator* comm_;
  EnvConfig env_;
  model::ModelConfig model_config_;
  TrainConfig train_;
  std::shared_ptr<model::RoutingModelImpl> model_;
  std::unique_ptr<torch::optim::Optimizer> optimizer_;
  std::unique_ptr<ReinforceStep> step_;
  at::Generator gen_;
  std::unique_ptr<RewardNormalizer> normalizer_;
  std::vector<LoadedDataset> validation_;
  EvalConfig validation_eval_;
  std::unique_ptr<MetricsLog> metrics_, validation_log_;
  RunPosition position_;
  MetricsInterval interval_;
  Clock::time_point interval_start_ = Clock::now(), session_start_ = Clock::now();
  double elapsed_before_ = 0;
};

void Run::setup() {
  env_ = read_env_config(config_);
  model_config_ = model::read_model_config(config_, env_.protocol, env_.variants);
  train_ = read_train_config(config_, env_.protocol);
  for (const auto& f : train_.validation_files) {
    if (!file_exists(f)) throw ConfigError(config_.origin("train.validation_files") + ": validation file " + f + " does not exist");
  }
  for (const auto& f : train_.validation_references) {
    if (f != "none" && !file_exists(f)) {
      throw ConfigError(config_.origin("train.validation_references") + ": reference file " + f + " does not exist");
    }
  }
  use_single_threaded_kernels();

  // One logger: the console and the run's log.txt (rank 0's; the other ranks report warnings only).
  auto console = std::make_shared<spdlog::sinks::stdout_color_sink_mt>();
  std::shared_ptr<spdlog::logger> logger;
  if (writer()) {
    auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(dir_.file("log.txt"), /*truncate=*/!resume_);
    logger = std::make_shared<spdlog::logger>("nco", spdlog::sinks_init_list{console, file_sink});
    logger->set_pattern("[%Y-%m-%d %H:%M:%S] %v");
  } else {
    logger = std::make_shared<spdlog::logger>("nco", console);
    logger->set_pattern("[%Y-%m-%d %H:%M:%S] [rank " + std::to_string(comm_->rank()) + "] %v");
    logger->set_level(spdlog::level::warn);
  }
  logger->flush_on(spdlog::level::info);  // a killed run keeps every line it logged
  spdlog::set_default_logger(logger);

  const auto seed = static_cast<uint64_t>(config_.get_int("seed"));
  torch::manual_seed(seed);  // the model's initial weights
  model_ = model::build_model(model_config_);
  gen_ = at::make_generator<at::CPUGeneratorImpl>(seed);
  optimizer_ = make_optimizer(train_, *model_);
  if (comm_) {
    // One shard per rank, each rank single-threaded: the numbers of one process with W shards.
    const int64_t shards = training_shards(train_, model_config_);
    if (shards != comm_->world()) {
      throw ConfigError(config_.origin("train.shards") + ": a data-parallel run of " + std::to_string(comm_->world()) +
                        " ranks runs one shard per rank; train.shards is " + std::to_string(shards));
    }
    comm_->broadcast_parameters(*model_);
    step_ = std::make_unique<ReinforceStep>(*model_, shards, 1, comm_);
    spdlog::info("data-parallel: {} ranks, one shard each; {} bytes of gradients summed per step", comm_->world(),
                 model::parameter_count(*model_) * static_cast<int64_t>(sizeof(float)));
  } else {
    step_ = std::make_unique<ReinforceStep>(*model_, training_shards(train_, model_config_), worker_count(train_.threads));
  }
  normalizer_ = make_reward_normalizer(train_);
  metrics_ = std::make_unique<MetricsLog>(dir_.file("metrics.csv"), kMetricsHeader);
  validation_log_ = std::make_unique<MetricsLog>(dir_.file("validation.csv"), kValidationHeader);
  build_validation();
}

void Run::build_validation() {
  // Validation decodes as nco-eval does (greedy, every POMO start, optional x8), with its own
  // generator for MVMoE-L's draws, so it never disturbs the training stream.
  validation_eval_.aug = train_.validation_aug ? 8 : 1;
  validation_eval_.pomo_size = env_.pomo_size;
  validation_eval_.seed = config_.get_int("seed");
  validation_eval_.threads = train_.threads;
  // A fixed set per configured variant, from its own generator (seed + 1), so that it does not
  // depend on where training stands.
  if (train_.validation_size > 0) {
    auto val_gen = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(config_.get_int("seed")) + 1);
    for (const auto& v : train_.validation_variants.empty() ? env_.variants : train_.validation_variants) {
      LoadedDataset ds;
      ds.spec.name = "generated";
      ds.variant = v.name();
      ds.instances = generate({env_.protocol, env_.size, env_.capacity, env_.duration_limit_cap}, v, train_.validation_size, val_gen);
      validation_.push_back(std::move(ds));
    }
  }
  for (std::size_t i = 0; i < train_.validation_files.size(); ++i) {
    DatasetSpec spec;
    spec.name = spec.data = train_.validation_files[i];
    spec.variant = variant_from_path(spec.data);
    if (!train_.validation_references.empty() && train_.validation_references[i] != "none") {
      spec.reference = train_.validation_references[i];
    }
    validation_.push_back(load_dataset(spec, env_.protocol, validation_eval_));
  }
}

void Run::set_lr_for_epoch(int64_t epoch) {
  // MultiStepLR stepped once per epoch: epoch e runs at lr * gamma^(milestones below e).
  double lr = train_.lr;
  for (auto m : train_.milestones) {
    if (m < epoch) lr *= train_.gamma;
  }
  for (auto& group : optimizer_->param_groups()) group.options().set_lr(lr);
}

double Run::current_lr() const { return optimizer_->param_groups().front().options().get_lr(); }

void Run::train_batch(int64_t batch_size) {
  const TrainingBatch batch = draw_training_batch(env_, train_, batch_size, gen_);
  const StepStats st = step_->run(*optimizer_, normalizer_.get(), train_, env_, batch.instances, gen_);
  interval_.reward += st.mean_reward;
  interval_.best += st.best_reward;
  interval_.loss += st.loss;
  interval_.aux += st.aux_loss;
  interval_.grad += st.grad_norm;
  interval_.count += 1;
  interval_.instances += batch_size;
  if (std::find(interval_.variants.begin(), interval_.variants.end(), batch.label) == interval_.variants.end()) {
    interval_.variants.push_back(batch.label);
  }
  ++position_.step;
  position_.instances += batch_size;
}

void Run::log_interval() {
  if (interval_.count == 0) return;
  const double seconds = std::chrono::duration<double>(Clock::now() - interval_start_).count();
  const double n = static_cast<double>(interval_.count);
  const double elapsed = elapsed_before_ + std::chrono::duration<double>(Clock::now() - session_start_).count();
  metrics_->add({std::to_string(position_.epoch), std::to_string(position_.step), join(interval_.variants, "|"),
                 num(interval_.reward / n), num(interval_.best / n), num(interval_.loss / n), num(interval_.aux / n),
                 num(current_lr()), num(interval_.grad / n), num(seconds > 0 ? interval_.instances / seconds : 0),
                 num(elapsed)});
  if (writer()) metrics_->flush();
  interval_ = MetricsInterval{};
  interval_start_ = Clock::now();
}

void Run::validate(int64_t epoch) {
  // Rank 0 validates while the others wait (validation may take long: a generous timeout).
  if (!writer()) {
    comm_->barrier(std::chrono::hours(24));
    return;
  }
  for (const auto& v : validation_) {
    const GapSummary g = summarize(evaluate(*model_, v, validation_eval_).scores);
    validation_log_->add({std::to_string(epoch), std::to_string(position_.step), v.spec.name, v.variant,
                          std::to_string(g.instances), std::to_string(validation_eval_.aug), num(g.obj),
                          g.gap_pct ? num(*g.gap_pct) : ""});
    spdlog::info("validation epoch {} {} {}: mean cost {:.6f}{} over {} instances{}", epoch, v.spec.name, v.variant, g.obj,
                 g.gap_pct ? fmt::format(", gap {:.3f}%", *g.gap_pct) : std::string(), g.instances,
                 train_.validation_aug ? " (x8)" : "");
  }
  validation_log_->flush();
  if (comm_) comm_->barrier(std::chrono::hours(24));
}

void Run::save_checkpoint(const std::string& path) {
  if (!writer()) return;  // every rank holds the same state: rank 0 keeps it
  position_.elapsed = elapsed_before_ + std::chrono::duration<double>(Clock::now() - session_start_).count();
  io::TorchArchiveWriter w;
  auto& p = w.pickle();
  p.empty_dict().mark();
  p.str("format").str("nco-checkpoint");
  p.str("version").integer(1);
  p.str("config").str(config_.dump());
  model::write_model_entries(w, *model_, model_config_);
  std::ostringstream optimizer_bytes;
  {
    torch::serialize::OutputArchive archive;
    optimizer_->save(archive);
    archive.save_to(optimizer_bytes);
  }
  p.str("optimizer").bytes(optimizer_bytes.str());
  p.str("rng");
  model::write_tensor(w, gen_.get_state());
  p.str("progress").empty_dict().mark();
  p.str("epoch").integer(position_.epoch).str("batch").integer(position_.batch).str("step").integer(position_.step);
  p.str("instances").integer(position_.instances).str("elapsed").number(position_.elapsed);
  p.setitems();
  p.str("interval").empty_dict().mark();
  p.str("reward").number(interval_.reward).str("best").number(interval_.best).str("loss").number(interval_.loss);
  p.str("aux").number(interval_.aux).str("grad").number(interval_.grad).str("count").integer(interval_.count);
  p.str("instances").integer(interval_.instances).str("variants").str(join(interval_.variants, "|"));
  p.setitems();
  p.str("reward_means").empty_dict().mark();
  if (normalizer_) {
    for (const auto& [key, mean] : normalizer_->means()) p.str(std::to_string(key)).number(mean);
  }
  p.setitems();
  p.str("metrics_rows").integer(static_cast<int64_t>(metrics_->rows()));
  p.str("validation_rows").integer(static_cast<int64_t>(validation_log_->rows()));
  p.setitems();
  const std::string bytes = w.finish("checkpoint");
  // The last checkpoint becomes the previous one (a rename, atomic), so a damaged last.pt can
  // fall back to it.
  if (path == dir_.last_checkpoint() && file_exists(path)) {
    if (std::rename(path.c_str(), dir_.previous_checkpoint().c_str()) != 0) {
      throw Error(path + ": cannot keep it as " + dir_.previous_checkpoint() + ": " + std::strerror(errno));
    }
  }
  write_file_atomic(path, bytes);
}

void Run::restore() {
  // The last checkpoint, or the one before it if the last is damaged (a disk fault, a crash in
  // the middle of a copy): the run resumes exactly from whichever it restores.
  std::string path = dir_.last_checkpoint();
  TrainingCheckpoint state;
  try {
    if (!file_exists(path)) throw DataError(path + ": missing");
    state = read_training_checkpoint(path);
  } catch (const DataError& e) {
    const std::string previous = dir_.previous_checkpoint();
    if (!file_exists(previous)) throw;
    spdlog::warn("{}; resuming from the previous checkpoint {}", e.what(), previous);
    try {
      state = read_training_checkpoint(previous);
    } catch (const DataError& e2) {
      throw DataError(std::string(e.what()) + "; and the previous checkpoint: " + e2.what());
    }
    path = previous;
  }
  // The checkpoint must belong to this run: its configuration is the run's.
  const auto changed = Config::from_yaml(config_.schema(), state.config, path + ": field 'config'").differences(config_);
  if (!changed.empty()) {
    throw DataError(path + ": written by a run with another configuration (checkpoint -> this run: " + join(changed, "; ") + ")");
  }
  model::load_state_dict(*model_, model::state_dict(*state.model), path);
  try {
    torch::serialize::InputArchive in;
    std::istringstream bytes(state.optimizer);
    in.load_from(bytes);
    optimizer_->load(in);
    gen_.set_state(state.rng);
  } catch (const c10::Error& e) {
    throw DataError(path + ": field 'optimizer' or 'rng' is corrupt: " + e.what_without_backtrace());
  }
  position_ = state.position;
  elapsed_before_ = position_.elapsed;
  interval_ = state.interval;
  if (normalizer_) normalizer_->set_means(state.reward_means);
  if (writer()) {
    metrics_->restore(state.metrics_rows);
    validation_log_->restore(state.validation_rows);
  }
  spdlog::info("resumed {} at epoch {}, batch {} (step {})", path, position_.epoch, position_.batch, position_.step);
}

int Run::agreed_stop_signal(int local) const {
  if (!comm_) return local;
  // One tiny all-reduce per step: a signal any rank got stops all of them after the same step.
  const double any = comm_->sum({local != 0 ? 1.0 : 0.0}).front();
  return any > 0 ? (local != 0 ? local : SIGTERM) : 0;
}

TrainResult Run::go() {
  setup();
  if (resume_) {
    restore();
  } else if (writer()) {
    write_file_atomic(dir_.config(), config_.dump());
  }
  spdlog::info("{} ({}) on {}: {} parameters, {} threads, {} variants, N={}, batch {}, {} instances per epoch, {} epochs",
               model_config_.backbone, attention_mask_name(model_config_.strategy.mask) + "/" + model_config_.strategy.context,
               protocol_name(env_.protocol), model::parameter_count(*model_), at::get_num_threads(), env_.variants.size(),
               env_.size, train_.batch_size, train_.instances_per_epoch, train_.epochs);
  spdlog::info("training arithmetic: {}", model::describe_training_arithmetic(train_.fast_attention, train_.fast_encoder, train_.fast_pointer));
  install_stop_handlers();
  const int64_t per_epoch = train_.batches_per_epoch();
  Progress progress(train_.epochs * per_epoch, position_.step);
  interval_start_ = session_start_ = Clock::now();
  TrainResult result;
  while (position_.epoch <= train_.epochs) {
    set_lr_for_epoch(position_.epoch);
    while (position_.batch < per_epoch) {
      const int64_t size = std::min(train_.batch_size, train_.instances_per_epoch - position_.batch * train_.batch_size);
      train_batch(size);
      ++position_.batch;
      if (position_.step % train_.log_every == 0) {
        const double n = static_cast<double>(interval_.count);
        const double seconds = std::chrono::duration<double>(Clock::now() - interval_start_).count();
        char status[160];
        std::snprintf(status, sizeof status, "epoch %ld/%ld step %ld  loss %.4f  cost %.4f  %.1f inst/s",
                      static_cast<long>(position_.epoch), static_cast<long>(train_.epochs), static_cast<long>(position_.step),
                      interval_.loss / n, -interval_.best / n, seconds > 0 ? interval_.instances / seconds : 0.0);
        log_interval();
        progress.update(position_.step, status);
      }
      if (train_.checkpoint_every_steps > 0 && position_.step % train_.checkpoint_every_steps == 0) {
        save_checkpoint(dir_.last_checkpoint());
      }
      const int sig = agreed_stop_signal(stop_after_steps > 0 && position_.step == stop_after_steps ? SIGTERM : stop_signal());
      if (sig) {
        progress.finish();
        save_checkpoint(dir_.last_checkpoint());
        spdlog::info("stopped by signal {} at epoch {}, step {}; resume with: nco-train --resume {}", sig, position_.epoch,
                     position_.step, dir_.path());
        result.stop_signal = sig;
        result.steps = position_.step;
        return result;
      }
    }
    const int64_t finished = position_.epoch;
    if (train_.validate_every > 0 && finished % train_.validate_every == 0 && !validation_.empty()) validate(finished);
    position_.epoch = finished + 1;  // the next position: the next epoch's first batch
    position_.batch = 0;
    save_checkpoint(dir_.last_checkpoint());
    if (train_.checkpoint_every > 0 && finished % train_.checkpoint_every == 0) save_checkpoint(dir_.epoch_checkpoint(finished));
  }
  progress.finish();
  log_interval();
  result.finished = true;
  result.steps = position_.step;
  result.digest = weights_digest(*model_);
  if (writer()) {
    model::save_model(dir_.file("model.pt"), *model_, model_config_);
    write_file_atomic(dir_.file("weights.sha256"), result.digest + "\n");
  }
  spdlog::info("finished {} steps; model: {}", position_.step, dir_.file("model.pt"));
  return result;
}

}  // namespace

void set_stop_after_steps_for_testing(int64_t steps) { stop_after_steps = steps; }

std::string weights_digest(const torch::nn::Module& model) {
  Sha256 sha;
  for (const auto& p : model.parameters()) {
    const auto c = p.detach().contiguous().to(torch::kFloat32);
    sha.update(c.data_ptr(), c.nbytes());
  }
  return sha.hex();
}

TrainResult train(const Config& config, const RunDirectory& dir, bool resume, Communicator* communicator) {
  Run run(config, dir, resume, communicator);
  return run.go();
}

}  // namespace nco::train
