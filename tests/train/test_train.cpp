// The trainer: every backbone and strategy trains, training improves a fixed validation set,
// runs are deterministic, and a stopped run resumes to the same weights.
#include <catch2/catch.hpp>

#include <torch/types.h>

#include <cstdio>
#include <functional>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "io/zip.h"
#include "support/temp_dir.h"
#include "catalog/catalog.h"
#include "config/run_config.h"
#include "config/train_config.h"
#include "models/fast_decoder.h"
#include "train/trainer.h"

using namespace nco;
using namespace nco::test;

namespace {

// A tiny run: 1 epoch of 2 batches of 4 instances at N=10, a 1-layer d=16 model.
Config tiny(const std::string& backbone, const std::string& strategy, const std::string& dir,
            std::vector<std::string> extra = {}) {
  const model::BackboneInfo& info = model::backbone_info(backbone);
  const bool rf = info.home == Protocol::RouteFinder;
  std::vector<std::string> o{"run.dir=" + dir,
                             "env.protocol=" + protocol_name(info.home),
                             "env.size=10",
                             "env.capacity=20",
                             "model.backbone=" + backbone,
                             "model.strategy=" + strategy,
                             "model.embedding_dim=16",
                             "model.heads=2",
                             "model.encoder_layers=1",
                             "model.ff_hidden=32",
                             "train.epochs=1",
                             "train.instances_per_epoch=8",
                             "train.batch_size=4",
                             "train.lr=1e-3",
                             "train.threads=1",
                             "train.log_every=1"};
  o.push_back(info.single_task ? "env.variants=[VRPTW]" : rf ? "env.variants=all" : "env.variants=[CVRP, VRPB, OVRPTW]");
  if (rf) o.push_back("train.grad_clip=1.0");
  o.insert(o.end(), extra.begin(), extra.end());
  return Config::load(run_config_schema(), {}, o);
}

std::vector<double> column(const std::string& csv, std::size_t index) {
  std::vector<double> out;
  const auto lines = split(read_file(csv), '\n');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    out.push_back(*parse_double(split(lines[i], ',')[index]));
  }
  return out;
}

}  // namespace

TEST_CASE("every backbone trains with PRE, FGE and CARM: finite losses, a digest, a model file") {
  for (const auto& backbone : model::backbone_names()) {
    for (const auto& strategy : model::compared_strategy_names()) {
      DYNAMIC_SECTION(backbone << " " << strategy) {
        TempDir dir;
        const auto run = train::RunDirectory::create(dir.file("run"));
        const auto result = train::train(tiny(backbone, strategy, run.path()), run, false);
        CHECK(result.finished);
        CHECK(result.steps == 2);
        CHECK(result.digest.size() == 64);
        for (double loss : column(run.file("metrics.csv"), 5)) CHECK(std::isfinite(loss));
        CHECK(file_exists(run.file("model.pt")));
        CHECK(file_exists(run.file("config.resolved.yaml")));
        CHECK(read_file(run.file("weights.sha256")) == result.digest + "\n");
      }
    }
  }
}

TEST_CASE("the same config and seed give the same weights, and another seed does not") {
  TempDir dir;
  auto digest = [&](const std::string& name, const std::string& seed) {
    const auto run = train::RunDirectory::create(dir.file(name));
    return train::train(tiny("mvmoe", "carm", run.path(), {"seed=" + seed}), run, false).digest;
  };
  const std::string a = digest("a", "5");
  CHECK(digest("b", "5") == a);
  CHECK(digest("c", "6") != a);
}

TEST_CASE("the activation budget changes no number, in either arithmetic and with two shards on two workers") {
  // Heads 16 wide, so that train.fast_attention's fused kernels run where the CPU has them; a
  // budget of 0 recomputes every step's activations, the default keeps them all, 1 MiB keeps the
  // first steps' and makes the two shards race for the rest.
  TempDir dir;
  int runs = 0;
  auto digest = [&](const std::string& fast, const std::string& budget) {
    const auto run = train::RunDirectory::create(dir.file("r" + std::to_string(runs++)));
    const auto digest = train::train(tiny("mtpomo", "pre", run.path(),
                                          {"model.embedding_dim=32", "train.batch_size=8", "train.instances_per_epoch=16",
                                           "train.shards=2", "train.threads=2", "env.size=20", "train.fast_attention=" + fast,
                                           "train.saved_activations_mib=" + budget}),
                                     run, false)
                            .digest;
    // The log says which arithmetic ran (train.fast_encoder and train.fast_pointer at their
    // defaults, true: the encoders' attention and the pointer keep or recompute their activations
    // from the same budget).
    CHECK(read_file(run.file("log.txt"))
              .find("training arithmetic: " + model::describe_training_arithmetic(fast == "true", true, true)) != std::string::npos);
    return digest;
  };
  for (const std::string fast : {"false", "true"}) {
    INFO("train.fast_attention=" << fast);
    const std::string kept = digest(fast, "1024");
    CHECK(digest(fast, "0") == kept);
    CHECK(digest(fast, "1") == kept);
  }
}

TEST_CASE("training improves the mean tour length of a fixed validation set") {
  TempDir dir;
  const auto run = train::RunDirectory::create(dir.file("run"));
  const Config config = tiny("mtpomo", "carm", run.path(),
                             {"env.size=20", "env.capacity=0", "env.variants=[CVRP]", "model.embedding_dim=32",
                              "model.heads=4", "model.encoder_layers=2", "model.ff_hidden=64", "train.epochs=6",
                              "train.instances_per_epoch=256", "train.batch_size=32", "train.log_every=8",
                              "train.validation_size=32", "train.threads=2"});
  REQUIRE(train::train(config, run, false).finished);
  const auto costs = column(run.file("validation.csv"), 6);
  REQUIRE(costs.size() == 6);
  INFO("validation mean cost per epoch: " << costs.front() << " ... " << costs.back());
  CHECK(costs.back() < 0.85 * costs.front());
}

TEST_CASE("resuming a stopped run ends with the weights of an uninterrupted one") {
  TempDir dir;
  const std::vector<std::string> longer{"train.epochs=3", "train.instances_per_epoch=16", "train.checkpoint_every_steps=3",
                                        "train.validation_size=4", "train.reward_normalization=exponential"};
  auto run_to_end = [&](const std::string& name) {
    const auto run = train::RunDirectory::create(dir.file(name));
    return train::train(tiny("routefinder", "carm", run.path(), longer), run, false);
  };
  const auto whole = run_to_end("whole");
  // Stop after a random number of steps (a signal between steps), then resume.
  for (int stop_after : {1, 5, 9}) {
    DYNAMIC_SECTION("stop after step " << stop_after) {
      const auto run = train::RunDirectory::create(dir.file("stopped" + std::to_string(stop_after)));
      const Config config = tiny("routefinder", "carm", run.path(), longer);
      train::set_stop_after_steps_for_testing(stop_after);
      const auto first = train::train(config, run, false);
      train::set_stop_after_steps_for_testing(0);
      CHECK_FALSE(first.finished);
      CHECK(first.steps == stop_after);
      const auto second = train::train(Config::from_yaml(run_config_schema(), read_file(run.config()), run.config()),
                                       train::RunDirectory::existing(run.path()), true);
      CHECK(second.finished);
      CHECK(second.digest == whole.digest);
      const auto a = column(run.file("metrics.csv"), 5), b = column(dir.file("whole/metrics.csv"), 5);
      CHECK(a == b);  // the same loss in every row
    }
  }
}

namespace {

// A copy of the zip archive `path` whose pickle (data.pkl) had `from` replaced by `to` (same
// length), with valid CRCs: a checkpoint missing a field, not a corrupt file.
void rename_pickle_key(const std::string& path, const std::string& from, const std::string& to) {
  const std::string bytes = read_file(path);
  const io::ZipReader zip(bytes, path);
  io::ZipWriter out;
  bool renamed = false;
  for (const auto& e : zip.entries()) {
    std::string data = zip.read(e);
    if (ends_with(e.name, "/data.pkl")) {
      const auto at = data.find(from);
      REQUIRE(at != std::string::npos);
      data.replace(at, from.size(), to);
      renamed = true;
    }
    out.add(e.name, data);
  }
  REQUIRE(renamed);
  write_file_atomic(path, out.finish());
}

}  // namespace

TEST_CASE("a damaged last checkpoint falls back to the previous one, and resumes exactly") {
  TempDir dir;
  const std::vector<std::string> longer{"train.epochs=2", "train.instances_per_epoch=16", "train.checkpoint_every_steps=1"};
  const auto whole_dir = train::RunDirectory::create(dir.file("whole"));
  const auto whole = train::train(tiny("mtpomo", "carm", whole_dir.path(), longer), whole_dir, false);
  struct Damage {
    const char* name;
    std::function<void(const std::string&)> apply;
  };
  const std::vector<Damage> damages{
      {"truncated", [](const std::string& p) { write_file_atomic(p, read_file(p).substr(0, 1000)); }},
      {"bit-flipped", [](const std::string& p) {
         std::string b = read_file(p);
         b[b.size() / 2] = static_cast<char>(b[b.size() / 2] ^ 0x10);
         write_file_atomic(p, b);
       }},
      {"a field removed", [](const std::string& p) { rename_pickle_key(p, "interval", "intervaX"); }},
      {"deleted", [](const std::string& p) { std::remove(p.c_str()); }},
  };
  for (const auto& damage : damages) {
    DYNAMIC_SECTION(damage.name) {
      const auto run = train::RunDirectory::create(dir.file(std::string("stopped-") + damage.name));
      const Config config = tiny("mtpomo", "carm", run.path(), longer);
      train::set_stop_after_steps_for_testing(5);
      CHECK_FALSE(train::train(config, run, false).finished);
      train::set_stop_after_steps_for_testing(0);
      REQUIRE(file_exists(run.previous_checkpoint()));
      damage.apply(run.last_checkpoint());
      const auto resumed = train::train(config, train::RunDirectory::existing(run.path()), true);
      CHECK(resumed.finished);
      CHECK(resumed.digest == whole.digest);
      const std::string log = read_file(run.file("log.txt"));
      CHECK(log.find("resuming from the previous checkpoint") != std::string::npos);
    }
  }
  SECTION("both checkpoints damaged: one error naming both files and what is wrong") {
    const auto run = train::RunDirectory::create(dir.file("both"));
    const Config config = tiny("mtpomo", "carm", run.path(), longer);
    train::set_stop_after_steps_for_testing(5);
    CHECK_FALSE(train::train(config, run, false).finished);
    train::set_stop_after_steps_for_testing(0);
    rename_pickle_key(run.last_checkpoint(), "progress", "progresX");
    write_file_atomic(run.previous_checkpoint(), "not a zip");
    CHECK_THROWS_WITH(train::train(config, train::RunDirectory::existing(run.path()), true),
                      Catch::Contains(run.last_checkpoint() + ": not a complete training checkpoint (no field 'progress')") &&
                          Catch::Contains(run.previous_checkpoint()));
  }
  SECTION("a checkpoint of another configuration is refused by key") {
    const auto run = train::RunDirectory::create(dir.file("other"));
    train::set_stop_after_steps_for_testing(3);
    CHECK_FALSE(train::train(tiny("mtpomo", "carm", run.path(), longer), run, false).finished);
    train::set_stop_after_steps_for_testing(0);
    std::vector<std::string> other = longer;
    other.push_back("train.lr=0.5");
    CHECK_THROWS_WITH(train::train(tiny("mtpomo", "carm", run.path(), other), train::RunDirectory::existing(run.path()), true),
                      Catch::Contains("written by a run with another configuration (checkpoint -> this run: train.lr: 0.001 -> 0.5)"));
  }
}

TEST_CASE("bad runs fail before training with a clear error") {
  TempDir dir;
  auto attempt = [&](std::vector<std::string> extra) {
    const Config c = tiny("mtpomo", "pre", dir.file("bad"), std::move(extra));
    return train::train(c, train::RunDirectory::create(dir.file("bad")), false);
  };
  CHECK_THROWS_WITH(attempt({"train.validation_files=[" + dir.file("missing.pkl") + "]"}),
                    Catch::Contains("validation file") && Catch::Contains("missing.pkl"));
  CHECK_THROWS_AS(Config::load(run_config_schema(), {}, {"train.bacth_size=4"}), ConfigError);
  CHECK_THROWS_WITH(Config::load(run_config_schema(), {}, {"train.lr=fast"}), Catch::Contains("expected a number"));
  // A directory that already holds a run.
  const auto run = train::RunDirectory::create(dir.file("done"));
  REQUIRE(train::train(tiny("mtpomo", "pre", run.path()), run, false).finished);
  CHECK_THROWS_WITH(train::RunDirectory::create(dir.file("done")), Catch::Contains("already holds a run"));
  CHECK_THROWS_WITH(train::RunDirectory::existing(dir.file("nothing")), Catch::Contains("no such run directory"));
  // A checkpoint write interrupted midway leaves a temp file beside an intact last.pt.
  write_file_atomic(dir.file("done/checkpoints/last.pt.tmp.abc123"), "half a checkpoint");
  CHECK_NOTHROW(train::RunDirectory::existing(dir.file("done")));
}

TEST_CASE("validation on published files with references reports gaps as nco-eval computes them") {
  TempDir dir;
  const auto run = train::RunDirectory::create(dir.file("run"));
  const std::string data = std::string(NCO_TEST_DATA_DIR) + "/mvmoe/CVRP/";
  const Config config = tiny("mtpomo", "pre", run.path(),
                             {"train.validation_files=[" + data + "cvrp50_uniform.pkl, " + data + "cvrp50_uniform.pkl]",
                              "train.validation_references=[" + data + "hgs_cvrp50_uniform.pkl, none]"});
  REQUIRE(train::train(config, run, false).finished);
  const auto lines = split(read_file(run.file("validation.csv")), '\n');
  REQUIRE(lines.size() >= 3);
  CHECK(lines[0] == "epoch,step,dataset,variant,instances,augment,mean_cost,gap_pct");
  const auto with_ref = split(lines[1], ','), without = split(lines[2], ',');
  CHECK(with_ref[4] == "20");
  const auto gap = parse_double(with_ref[7]);
  REQUIRE(gap);
  CHECK(*gap > 0.0);  // an untrained model against HGS
  CHECK(without[7].empty());
  CHECK(with_ref[6] == without[6]);  // the same instances, the same decoding

  CHECK_THROWS_WITH(train::read_train_config(tiny("mtpomo", "pre", dir.file("bad"),
                                                 {"train.validation_files=[" + data + "cvrp50_uniform.pkl]",
                                                  "train.validation_references=[a, b]"}),
                                            Protocol::Mvmoe),
                    Catch::Contains("2 entries for 1 train.validation_files"));
}

TEST_CASE("train.saved_activations_mib: a non-negative budget, refused beyond 1 TiB") {
  TempDir dir;
  CHECK(train::read_train_config(tiny("mtpomo", "pre", dir.file("a"), {}), Protocol::Mvmoe).saved_activations_mib == 1024);
  CHECK(train::read_train_config(tiny("mtpomo", "pre", dir.file("b"), {"train.saved_activations_mib=0"}), Protocol::Mvmoe)
            .saved_activations_mib == 0);
  CHECK_THROWS_WITH(train::read_train_config(tiny("mtpomo", "pre", dir.file("c"), {"train.saved_activations_mib=-1"}),
                                             Protocol::Mvmoe),
                    Catch::Contains("train.saved_activations_mib"));
  CHECK_THROWS_WITH(train::read_train_config(tiny("mtpomo", "pre", dir.file("d"), {"train.saved_activations_mib=2000000"}),
                                             Protocol::Mvmoe),
                    Catch::Contains("at most 1048576"));
}
