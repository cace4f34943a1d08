// The catalog's promise: a backbone, a context module and a strategy preset registered from outside
// the library (here, this test binary) are first-class. Help lists them, config validation accepts
// them and names them in errors, and a model built from them trains.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "models/builtins/builtins.h"
#include "catalog/catalog.h"
#include "models/model.h"
#include "models/query.h"
#include "support/temp_dir.h"
#include "config/run_config.h"
#include "train/trainer.h"

using namespace nco;
using namespace nco::model;
using nco::test::TempDir;

namespace {

// A context module of its own: the query from [h_last, C_t] through one bias-free linear layer of
// a name of its own, so a trained model shows it was used.
class DummyContext final : public ContextModule {
 public:
  DummyContext(torch::nn::Module& owner, int64_t dim, int64_t context_width, const QueryNames&)
      : project(owner.register_module("dummy_query", torch::nn::Linear(torch::nn::LinearOptions(dim + context_width, dim).bias(false)))) {}
  QueryParts query(const at::Tensor& h_last, const at::Tensor& context) override {
    return {project(torch::cat({h_last, context}, -1)), at::Tensor()};
  }

 private:
  torch::nn::Linear project;
};

// Registered before main(), as a program's own registration would be, so the run schema (built on
// first use) sees them. The dummy backbone builds the default backbone's network.
const bool kDummiesRegistered = [] {
  register_builtins();
  BackboneInfo b;
  b.name = "dummy_backbone";
  b.summary = "a test's own backbone";
  b.home = Protocol::Mvmoe;
  const auto base = std::any_cast<BackboneFactory>(default_backbone().build);
  b.build = BackboneFactory([base](const ModelConfig& c) { return base(c); });
  register_backbone(std::move(b));
  register_context_module({"dummy_context", "a test's own context module",
                           ContextModuleFactory([](torch::nn::Module& owner, int64_t dim, int64_t m, const QueryNames& n) {
                             return std::unique_ptr<ContextModule>(std::make_unique<DummyContext>(owner, dim, m, n));
                           })});
  register_strategy({"dummy_strategy", "a test's own preset", AttentionMask::Unvisited, "dummy_context"});
  return true;
}();

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a registered dummy backbone, context module and strategy appear in the help of their keys") {
  REQUIRE(kDummiesRegistered);
  const std::string help = list_keys(run_config_schema());
  CHECK_THAT(help, Catch::Contains("dummy_backbone (a test's own backbone)"));
  CHECK_THAT(help, Catch::Contains("dummy_strategy (a test's own preset)"));
  CHECK_THAT(help, Catch::Contains("dummy_context (a test's own context module)"));
  // And so does every built-in one, from the same registries.
  for (const auto& name : backbone_names()) CHECK_THAT(help, Catch::Contains(name + " ("));
  for (const auto& name : QueryStrategy::preset_names()) CHECK_THAT(help, Catch::Contains(name + " ("));
}

TEST_CASE("config validation accepts the dummies and names them in its errors") {
  const Config c = Config::load(run_config_schema(), {}, {"model.backbone=dummy_backbone", "model.strategy=dummy_strategy"});
  const ModelConfig m = read_model_config(c, Protocol::Mvmoe, {Variant::parse("CVRP")});
  CHECK(m.backbone == "dummy_backbone");
  CHECK(m.strategy.context == "dummy_context");
  CHECK(m.strategy.mask == AttentionMask::Unvisited);
  CHECK(m.strategy.name() == "dummy_strategy");
  CHECK_THAT(error_of([] { Config::load(run_config_schema(), {}, {"model.backbone=dummy_backbon"}); }),
             Catch::Contains("dummy_backbone"));
  CHECK_THAT(error_of([] { QueryStrategy::preset("dummy_strategi"); }),
             Catch::Contains("unknown query strategy") && Catch::Contains("did you mean 'dummy_strategy'"));
  CHECK_THAT(error_of([] { backbone_info("nope"); }), Catch::Contains("dummy_backbone") && Catch::Contains("mtpomo"));
  CHECK_THROWS_AS(register_strategy({"dummy_strategy", "again", AttentionMask::Feasible, "dummy_context"}), std::logic_error);
  CHECK_THROWS_AS(register_strategy({"orphan", "no module", AttentionMask::Feasible, "no_such_context"}), std::logic_error);
}

TEST_CASE("a model of the dummy backbone and strategy holds the dummy layer and trains to the end") {
  TempDir dir;
  const auto run = train::RunDirectory::create(dir.file("run"));
  const Config config = Config::load(run_config_schema(), {},
                                     {"run.dir=" + run.path(), "env.size=10", "env.capacity=20", "env.variants=[CVRP, VRPTW]",
                                      "model.backbone=dummy_backbone", "model.strategy=dummy_strategy",
                                      "model.embedding_dim=16", "model.heads=2", "model.encoder_layers=1",
                                      "model.ff_hidden=32", "train.epochs=1", "train.instances_per_epoch=8",
                                      "train.batch_size=4", "train.threads=1"});
  ModelConfig m = read_model_config(config, Protocol::Mvmoe, {Variant::parse("CVRP")});
  torch::manual_seed(1);
  const auto before = build_model(m);
  bool has_layer = false;
  for (const auto& p : before->named_parameters()) has_layer = has_layer || p.key().find("dummy_query") != std::string::npos;
  CHECK(has_layer);
  const auto result = train::train(config, run, false);
  CHECK(result.finished);
  CHECK(result.steps == 2);
  CHECK(result.digest.size() == 64);
}
