#include "config/run_config.h"

#include "problem/env_config.h"
#include "catalog/model_config.h"
#include "config/eval_config.h"
#include "config/train_config.h"

namespace nco {

const ConfigSchema& run_config_schema() {
  static const ConfigSchema schema = [] {
    ConfigSchema s;
    s.add({"seed", ValueType::Int, "1234", "seed of every random draw (instances, sampling)"});
    s.add({"run.name", ValueType::String, "run", "name of the run (used in the run directory name)"});
    s.add({"run.dir", ValueType::String, "~", "run directory; null = runs/<name>", {}, true});
    add_env_keys(s);
    model::add_model_keys(s);
    train::add_train_keys(s);
    train::add_eval_keys(s);
    return s;
  }();
  return schema;
}

}  // namespace nco
