// The built-in backbones, context modules and strategy presets of nco.
#pragma once

namespace nco::model {

/// Registers every built-in entry in the catalog (catalog.h), in the order help lists them; a
/// second call does nothing. Every app calls it before it parses its command line (apps/app_common),
/// and so do the test mains; a program using the libraries calls it first.
void register_builtins();

}  // namespace nco::model
