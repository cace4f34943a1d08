// The Catch2 main of the torch tests: the model catalog holds the built-ins before any test runs,
// and the kernels run as in the apps, single-threaded in LibTorch and OpenBLAS
// (runtime/thread_layout.h). ctest runs test processes side by side (-j nproc), and OpenBLAS's
// own pool, two threads per process here, then spins on cores the other processes need: the x8
// MTPOMO golden test took 268-298 s of wall time at 11-14 % CPU beside a busy machine with the
// default pools, 19 s at 99 % with one thread each.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "models/builtins/builtins.h"
#include "runtime/thread_layout.h"

int main(int argc, char** argv) {
  nco::train::use_single_threaded_kernels();
  nco::model::register_builtins();
  return Catch::Session().run(argc, argv);
}
