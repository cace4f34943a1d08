#include "runtime/signals.h"

#include <atomic>
#include <csignal>

namespace nco::train {

namespace {

std::atomic<int> requested{0};

extern "C" void on_stop_signal(int sig) {
  if (requested.load() == sig) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  requested.store(sig);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int stop_signal() { return requested.load(); }

}  // namespace nco::train
