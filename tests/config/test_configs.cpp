// Every run configuration shipped in configs/ loads and passes every section's checks, so a typo
// in one of them fails here rather than hours into a run (the sweep files of configs/sweeps/ are
// checked by test_sweep).
#include <catch2/catch.hpp>

#include <dirent.h>

#include <functional>

#include "core/config.h"
#include "core/strings.h"
#include "problem/env_config.h"
#include "catalog/model_config.h"
#include "config/eval_config.h"
#include "config/run_config.h"
#include "config/train_config.h"

using namespace nco;

namespace {

void collect_yaml(const std::string& dir, std::vector<std::string>& out) {
  DIR* d = opendir(dir.c_str());
  REQUIRE(d != nullptr);
  while (const dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    const std::string path = dir + "/" + name;
    if (ends_with(name, ".yaml")) out.push_back(path);
    else if (e->d_type == DT_DIR && name != "sweeps") collect_yaml(path, out);  // sweep files: test_sweep
  }
  closedir(d);
}

}  // namespace

TEST_CASE("every shipped configuration loads and passes its checks") {
  std::vector<std::string> files;
  collect_yaml(std::string(NCO_TEST_DATA_DIR) + "/../../configs", files);
  CHECK(files.size() >= 40);
  for (const auto& f : files) {
    INFO(f);
    const Config c = Config::load(run_config_schema(), {f});
    const EnvConfig env = read_env_config(c);
    CHECK_NOTHROW(model::read_model_config(c, env.protocol, env.variants));
    CHECK_NOTHROW(train::read_train_config(c, env.protocol));
    CHECK_NOTHROW(train::read_eval_config(c));
  }
}

TEST_CASE("the run schema has consistent defaults") {
  const Config c(run_config_schema());
  CHECK(c.get_string("env.protocol") == "mvmoe");
  CHECK(c.get_int("env.size") == 50);
  CHECK(c.is_null("run.dir"));
  CHECK_THROWS_AS(Config::load(run_config_schema(), {}, {"env.protocl=mvmoe"}), ConfigError);
}
