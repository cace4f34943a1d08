#include "config/eval_config.h"

#include <algorithm>

#include "core/error.h"
#include "core/strings.h"
#include "config/suites.h"

namespace nco::train {

namespace {

// A key's help from a registry of {name, summary} entries: "intro name (summary); ... ."
template <typename Registry>
std::string registry_help(const std::string& intro, const Registry& registry) {
  std::string help = intro;
  for (const auto& entry : registry) help += std::string(" ") + entry.name + " (" + entry.summary + ");";
  help.back() = '.';
  return help;
}

}  // namespace

void add_eval_keys(ConfigSchema& s) {
  s.add({"data.root", ValueType::String, "data",
         "folder with the published data: mvmoe/<VARIANT>/*.pkl, reld/*.txt, cvrplib-x/*.vrp, solomon/*.txt, "
         "routefinder/<variant>/test/*.npz (scripts/fetch_data.sh fetches the MVMoE part)"});
  s.add({"eval.suite", ValueType::String, "~", "named set of datasets with their references (see nco-eval --help)",
         suite_names(), true});
  s.add({"eval.aug", ValueType::Int, "8", "1 (none) or 8 (the dihedral transforms; the paper's numbers)"});
  s.add({"eval.offset", ValueType::Int, "0", "first instance of every file to evaluate"});
  s.add({"eval.num", ValueType::Int, "-1", "instances per file from eval.offset (-1: to the end)"});
  s.add({"eval.batch_size", ValueType::Int, "0", "instances decoded together; 0: as many as eval.max_batch_elements allows"});
  s.add({"eval.max_batch_elements", ValueType::Int, "16777216",
         "with eval.batch_size 0: bound on instances x aug x POMO x (N+1) per chunk (2^24 keeps N=1000 x8 within a few GB)"});
  s.add({"eval.task_elements", ValueType::Int, "65536",
         "models whose instances decode independently (all but MVMoE-L): the work is cut into tasks of about this many "
         "elements (instances x aug x POMO x (N+1), augmentations split for large N) so that a decoding step's tensors "
         "stay in a core's cache; never changes a result"});
  s.add({"eval.pomo_size", ValueType::Int, "0", "start nodes per instance; 0: the protocol's (N; MVMoE backhaul: 0.8 N)"});
  s.add({"eval.seed", ValueType::Int, "2024",
         "seed of MVMoE-L's test-time dense/MoE draws (the official test.py uses 2024) and of generated sets"});
  s.add({"eval.generated_num", ValueType::Int, "128", "instances of each generated set (suite 'large')"});
  s.add({"eval.threads", ValueType::Int, "0",
         "cores: the tasks decode on this many single-threaded workers (0: every core; never changes a greedy result)"});
  s.add({"eval.decode", ValueType::String, "greedy",
         "greedy: one tour from every POMO start; sampling: eval.samples tours sampled from every POMO start (best kept; "
         "deterministic for eval.seed and the same eval.threads and chunking, not independent of them)",
         {"greedy", "sampling"}});
  s.add({"eval.samples", ValueType::Int, "16", "sampling: sampled rollouts per instance and augmentation"});
  s.add({"eval.temperature", ValueType::Float, "1.0", "sampling: softmax temperature (below 1 sharper, above 1 flatter)"});
  s.add({"eval.factored_decoding", ValueType::Bool, "false",
         "decode with the decoder's linear maps of node embeddings out of the step loop (as train.factored_decoding): "
         "fewer products per step, float sums in another order, so a near-tie may choose another node; false: the "
         "official code's operations, bit for bit"});
  s.add({"eval.fast_attention", ValueType::Bool, "false",
         "the decoder's glimpse and pointer and the encoders' self-attention in nco's own fused kernels "
         "(models/fast_decoder.h, fast_encoder.h; AVX-512, or AVX2 + FMA where the CPU has no AVX-512): the same function "
         "to float round-off (about 1e-6), other bits, so a near-tie may choose another node; 2-4x faster decoding steps "
         "at N = 1000; with eval.factored_decoding the fastest evaluation. Where the CPU has neither the official path "
         "runs (nco-eval and nco-bench report which)"});
  s.add({"eval.improve.seconds", ValueType::Float, "0",
         "after decoding, run nco's classical solver from each instance's best tour for this many seconds (0: off); "
         "adds obj_improved and gap_improved_pct"});
  s.add({"eval.improve.iterations", ValueType::Int, "0",
         "the same with an iteration budget per instance (deterministic; with both, whichever ends first)"});
  s.add({"eval.search.method", ValueType::String, "none",
         registry_help("test-time search from the trained model (docs/SEARCH.md):", search_method_registry()),
         search_method_names()});
  s.add({"eval.search.beam", ValueType::Int, "4",
         "sgbs, sgbs-eas: beam width beta, the beam nodes kept per instance and augmentation (at most the POMO size; the "
         "search starts at the beta POMO starts whose greedy tours are best). Published default: 4 at N = 100"});
  s.add({"eval.search.expansion", ValueType::Int, "4",
         "sgbs, sgbs-eas: expansion gamma, the most probable children each beam node considers, its greedy child included "
         "(gamma - 1 are simulated per step). Published default: 4 at N = 100; beam = expansion = 1 is greedy decoding"});
  s.add({"eval.search.iterations", ValueType::Int, "~",
         "eas-emb, eas-lay: sampled iterations per instance after the greedy start (published default, ~: 200); "
         "sgbs-eas: loops of one EAS iteration and one SGBS (~: 28, the published code's). 0: the greedy start alone",
         {}, true});
  s.add({"eval.search.seconds", ValueType::Float, "0",
         "eas-*, sgbs-eas: time budget per instance in seconds of one core, checked after each iteration (a task of k "
         "instances stops after k times this); 0: the iteration budget alone; with both, whichever ends first. Results "
         "under a time budget depend on the machine's speed"});
  s.add({"eval.search.lr", ValueType::Float, "0.0041", "eas-*, sgbs-eas: Adam's learning rate (published: 0.0041)"});
  s.add({"eval.search.lambda", ValueType::Float, "~",
         "eas-*, sgbs-eas: weight of the imitation loss on the incumbent (~: 0.013 for EAS, the EAS paper's; 0.01 for "
         "sgbs-eas, the SGBS code's)",
         {}, true});
  s.add({"eval.improve.method", ValueType::String, "auto",
         registry_help("the classical solver's method:", solver::method_registry()), solver::method_names()});
}

EvalConfig read_eval_config(const Config& config) {
  EvalConfig e;
  auto at_least = [&](const char* key, int64_t min) { return config.get_int_at_least(key, min); };
  // A float key's value where `ok` holds it (NaN never does); otherwise one error naming the key.
  auto checked_float = [&](const char* key, bool (*ok)(double), const char* requirement) {
    const double v = config.get_float(key);
    if (!ok(v)) {
      throw ConfigError(config.origin(key) + ": key '" + key + "': must be " + requirement + ", got " + config.text(key));
    }
    return v;
  };
  e.data_root = config.get_string("data.root");
  if (!config.is_null("eval.suite")) e.suite = config.get_string("eval.suite");
  e.aug = config.get_int("eval.aug");
  if (e.aug != 1 && e.aug != 8) {
    throw ConfigError(config.origin("eval.aug") + ": key 'eval.aug': must be 1 or 8, got " + std::to_string(e.aug));
  }
  e.offset = at_least("eval.offset", 0);
  e.num = at_least("eval.num", -1);
  if (e.num == 0) throw ConfigError(config.origin("eval.num") + ": key 'eval.num': must be -1 (all) or positive");
  e.batch_size = at_least("eval.batch_size", 0);
  e.max_batch_elements = at_least("eval.max_batch_elements", 1);
  e.task_elements = at_least("eval.task_elements", 1);
  e.pomo_size = at_least("eval.pomo_size", 0);
  e.seed = config.get_int("eval.seed");
  e.generated_num = at_least("eval.generated_num", 1);
  e.threads = static_cast<int>(at_least("eval.threads", 0));
  e.decode = config.get_string("eval.decode") == "sampling" ? EvalConfig::Decode::Sampling : EvalConfig::Decode::Greedy;
  e.samples = at_least("eval.samples", 1);
  e.temperature = checked_float("eval.temperature", [](double v) { return v > 0; }, "positive");
  e.factored_decoding = config.get_bool("eval.factored_decoding");
  e.fast_attention = config.get_bool("eval.fast_attention");
  e.improve_seconds = checked_float("eval.improve.seconds", [](double v) { return v >= 0; }, "0 (off) or positive");
  e.improve_iterations = at_least("eval.improve.iterations", 0);
  e.improve_method = solver::parse_method(config.get_string("eval.improve.method"));
  e.search = parse_search_method(config.get_string("eval.search.method"));
  e.search_beam = at_least("eval.search.beam", 1);
  e.search_expansion = at_least("eval.search.expansion", 1);
  const bool loops = e.search == SearchMethod::SgbsEas;
  e.search_iterations = config.is_null("eval.search.iterations") ? (loops ? 28 : 200) : at_least("eval.search.iterations", 0);
  e.search_seconds = checked_float("eval.search.seconds", [](double v) { return v >= 0; }, "0 (none) or positive");
  e.search_lr = checked_float("eval.search.lr", [](double v) { return v > 0; }, "positive");
  e.search_lambda = config.is_null("eval.search.lambda") ? (loops ? 0.01 : 0.013)
                                                          : checked_float("eval.search.lambda", [](double v) { return v >= 0; }, "0 or more");
  if (e.searching() && e.decode != EvalConfig::Decode::Greedy) {
    throw ConfigError(config.origin("eval.search.method") + ": key 'eval.search.method': " + search_method_name(e.search) +
                      " makes its own rollouts; it needs eval.decode greedy, got " + config.text("eval.decode"));
  }
  return e;
}

std::string EvalConfig::search_budget() const {
  const std::string time_part = search_seconds > 0 ? " or " + format_double(search_seconds) + " s per instance" : "";
  const std::string training = ", lr " + format_double(search_lr) + ", lambda " + format_double(search_lambda);
  switch (search) {
    case SearchMethod::None: return "";
    case SearchMethod::Sgbs: return "beam " + std::to_string(search_beam) + ", expansion " + std::to_string(search_expansion);
    case SearchMethod::EasEmb:
    case SearchMethod::EasLay: return std::to_string(search_iterations) + " iterations" + time_part + training;
    case SearchMethod::SgbsEas:
      return std::to_string(search_iterations) + " loops" + time_part + ", beam " + std::to_string(search_beam) + ", expansion " +
             std::to_string(search_expansion) + training;
  }
  return "";
}

int64_t EvalConfig::instance_elements(int64_t size) const {
  const int64_t pomo = pomo_size > 0 ? pomo_size : size;
  return aug * pomo * (size + 1);
}

int64_t EvalConfig::chunk_instances(int64_t size) const {
  if (batch_size > 0) return batch_size;
  return std::max<int64_t>(1, max_batch_elements / instance_elements(size));
}

}  // namespace nco::train
