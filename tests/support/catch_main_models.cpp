// The Catch2 main of the torch tests: the model catalog holds the built-ins before any test runs.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "models/builtins/builtins.h"

int main(int argc, char** argv) {
  nco::model::register_builtins();
  return Catch::Session().run(argc, argv);
}
