// The schema of a run configuration: every key nco's apps read from YAML, with defaults and help.
// Later sections (model, train, eval) join here as their code lands.
#pragma once

#include "core/config.h"

namespace nco {

/// The full schema (built once).
const ConfigSchema& run_config_schema();

}  // namespace nco
