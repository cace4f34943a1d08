// SIGINT / SIGTERM as a request to stop at the next safe point (a trainer saves and exits).
// A second signal of the same kind terminates at once.
#pragma once

namespace nco::train {

/// Installs the handlers; idempotent.
void install_stop_handlers();
/// The signal that asked to stop, or 0.
int stop_signal();

}  // namespace nco::train
