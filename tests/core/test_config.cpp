#include <catch2/catch.hpp>

#include "core/config.h"
#include "core/error.h"
#include "support/temp_dir.h"

using namespace nco;
using nco::test::TempDir;

namespace {

ConfigSchema demo_schema() {
  ConfigSchema s;
  s.add({"seed", ValueType::Int, "1", "seed"});
  s.add({"train.batch_size", ValueType::Int, "64", "batch"});
  s.add({"train.lr", ValueType::Float, "1e-4", "learning rate"});
  s.add({"train.milestones", ValueType::IntList, "[4501]", "lr drops"});
  s.add({"train.clip", ValueType::Float, "~", "gradient clipping", {}, true});
  s.add({"model.strategy", ValueType::String, "pre", "query strategy", {"pre", "fge", "carm"}});
  s.add({"model.deterministic", ValueType::Bool, "false", "flag"});
  s.add({"env.variants", ValueType::StringList, "[CVRP]", "variants"});
  return s;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("defaults apply when nothing is set") {
  const auto schema = demo_schema();
  const Config c(schema);
  CHECK(c.get_int("train.batch_size") == 64);
  CHECK(c.get_float("train.lr") == Approx(1e-4));
  CHECK(c.get_ints("train.milestones") == std::vector<int64_t>{4501});
  CHECK(c.is_null("train.clip"));
  CHECK(c.origin("seed") == "default");
}

TEST_CASE("files extend base files and overrides win") {
  const auto schema = demo_schema();
  TempDir dir;
  dir.write("base.yaml", "seed: 7\ntrain:\n  batch_size: 128\n  lr: 0.001\n");
  const auto top = dir.write("top.yaml", "extends: base.yaml\ntrain:\n  batch_size: 32\nmodel:\n  strategy: carm\n");
  const Config c = Config::load(schema, {top}, {"train.lr=3e-4", "env.variants=[CVRP, VRPTW]"});
  CHECK(c.get_int("seed") == 7);                 // from the base
  CHECK(c.get_int("train.batch_size") == 32);    // the extending file wins
  CHECK(c.get_float("train.lr") == Approx(3e-4)); // the override wins
  CHECK(c.get_string("model.strategy") == "carm");
  CHECK(c.get_strings("env.variants") == std::vector<std::string>{"CVRP", "VRPTW"});
  CHECK(c.origin("train.batch_size") == top + ":3");
  CHECK(c.origin("train.lr").find("command-line override") != std::string::npos);
}

TEST_CASE("an unknown key names the file, the line and the nearest valid key") {
  const auto schema = demo_schema();
  TempDir dir;
  const auto f = dir.write("typo.yaml", "train:\n  lr: 0.1\n  bacth_size: 3\n");
  const auto msg = error_of([&] { Config::load(schema, {f}); });
  CHECK(msg.find(f + ":3") != std::string::npos);
  CHECK(msg.find("unknown key 'train.bacth_size'") != std::string::npos);
  CHECK(msg.find("did you mean 'train.batch_size'") != std::string::npos);
}

TEST_CASE("a key in the wrong section suggests the right one") {
  const auto schema = demo_schema();
  const auto msg = error_of([&] { Config::load(schema, {}, {"model.lr=0.1"}); });
  CHECK(msg.find("unknown key 'model.lr'") != std::string::npos);
  CHECK(msg.find("did you mean 'train.lr'") != std::string::npos);
}

TEST_CASE("type errors name the expected type") {
  const auto schema = demo_schema();
  CHECK(error_of([&] { Config::load(schema, {}, {"train.batch_size=abc"}); }).find("expected an integer, got 'abc'") !=
        std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"train.batch_size=1.5"}); }).find("expected an integer") !=
        std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"train.lr=fast"}); }).find("expected a number") != std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"model.deterministic=maybe"}); }).find("expected a boolean") !=
        std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"train.milestones=[1, x]"}); }).find("element 1") != std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"train.batch_size="}); }).find("got null") != std::string::npos);
  TempDir dir;
  const auto f = dir.write("section.yaml", "train: 5\n");
  CHECK(error_of([&] { Config::load(schema, {f}); }).find("'train' is a section") != std::string::npos);
}

TEST_CASE("choices are enforced with a suggestion") {
  const auto schema = demo_schema();
  const auto msg = error_of([&] { Config::load(schema, {}, {"model.strategy=fgee"}); });
  CHECK(msg.find("not one of {pre, fge, carm}") != std::string::npos);
  CHECK(msg.find("did you mean 'fge'") != std::string::npos);
}

TEST_CASE("malformed inputs are config errors, not crashes") {
  const auto schema = demo_schema();
  TempDir dir;
  CHECK(error_of([&] { Config::load(schema, {dir.file("missing.yaml")}); }).find("cannot open config file") !=
        std::string::npos);
  const auto bad = dir.write("bad.yaml", "train: [unclosed\n");
  CHECK(error_of([&] { Config::load(schema, {bad}); }).find("YAML syntax error") != std::string::npos);
  const auto a = dir.write("a.yaml", "extends: b.yaml\n");
  dir.write("b.yaml", "extends: a.yaml\n");
  CHECK(error_of([&] { Config::load(schema, {a}); }).find("'extends' cycle") != std::string::npos);
  CHECK(error_of([&] { Config::load(schema, {}, {"no_equals_sign"}); }).find("expected key=value") != std::string::npos);
  const auto list = dir.write("list.yaml", "- 1\n- 2\n");
  CHECK(error_of([&] { Config::load(schema, {list}); }).find("must be a mapping") != std::string::npos);
}

TEST_CASE("dump lists every key and loads back to the same values") {
  const auto schema = demo_schema();
  const Config c = Config::load(schema, {}, {"train.lr=0.00025", "env.variants=[VRPTW]", "train.clip=1.0"});
  const std::string dumped = c.dump();
  for (const auto& path : schema.paths()) {
    const auto leaf = path.substr(path.rfind('.') + 1);
    CHECK(dumped.find(leaf + ":") != std::string::npos);
  }
  TempDir dir;
  const Config back = Config::load(schema, {dir.write("dump.yaml", dumped)});
  CHECK(back.get_float("train.lr") == c.get_float("train.lr"));
  CHECK(back.get_strings("env.variants") == c.get_strings("env.variants"));
  CHECK(back.get_float("train.clip") == 1.0);
  CHECK(back.is_null("train.clip") == false);
  CHECK(back.dump() == dumped);
}

TEST_CASE("differences name the changed keys, and from_yaml reads a dump back") {
  const auto schema = demo_schema();
  const Config a = Config::load(schema, {}, {"train.lr=0.001"});
  const Config b = Config::load(schema, {}, {"train.lr=0.002", "seed=3"});
  const auto diff = a.differences(b);
  REQUIRE(diff.size() == 2);
  CHECK(diff[0] == "seed: 1 -> 3");
  CHECK(diff[1].rfind("train.lr: ", 0) == 0);
  CHECK(a.differences(Config::from_yaml(schema, a.dump(), "stored")).empty());
  CHECK_THROWS_WITH(Config::from_yaml(schema, "train: {bogus: 1}", "run/config.resolved.yaml"),
                    Catch::Contains("run/config.resolved.yaml") && Catch::Contains("unknown key 'train.bogus'"));
}

TEST_CASE("a copy of a configuration is independent of the original") {
  const auto schema = demo_schema();
  Config a(schema);
  a.apply_override("train.batch_size=32");
  Config b = a;
  b.apply_override("train.batch_size=16");
  b.apply_override("env.variants=[VRPTW]");
  CHECK(a.get_int("train.batch_size") == 32);
  CHECK(a.get_strings("env.variants") == std::vector<std::string>{"CVRP"});
  CHECK(b.get_int("train.batch_size") == 16);
  CHECK(a.differences(b).size() == 2);
}

TEST_CASE("a key whose default changed: stored records without it ran at the earlier default") {
  ConfigSchema schema = demo_schema();
  schema.add({"train.fused", ValueType::Bool, "true", "a switch that became the default", {}, false, "false"});
  const Config fresh(schema);
  CHECK(fresh.get_bool("train.fused"));                 // new runs get the new default
  const Config baseline = Config::baseline(schema);     // what leaving a key out means
  CHECK(baseline.text("train.fused") == "false");
  CHECK(baseline.text("train.batch_size") == "64");
  // A record written before the change has no line for the key: it ran at the earlier default.
  const Config old_record = Config::from_yaml(schema, "train: {batch_size: 32}", "old/config.resolved.yaml");
  CHECK_FALSE(old_record.get_bool("train.fused"));
  CHECK(old_record.get_int("train.batch_size") == 32);
  CHECK(old_record.differences(fresh) == std::vector<std::string>{"train.batch_size: 32 -> 64", "train.fused: false -> true"});
  // A record that names the key keeps its value, and a dump reads back unchanged.
  CHECK(Config::from_yaml(schema, "train: {fused: true}", "new").get_bool("train.fused"));
  CHECK(fresh.differences(Config::from_yaml(schema, fresh.dump(), "stored")).empty());
  CHECK_THAT(list_keys(schema), Catch::Contains("default: true  (default until it changed: false)"));
  ConfigSchema bad = demo_schema();
  CHECK_THROWS_WITH(bad.add({"train.flag", ValueType::Bool, "true", "h", {}, false, "maybe"}),
                    Catch::Contains("earlier default of train.flag"));
}
