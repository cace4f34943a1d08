// Tests whose data or tool is missing are SKIPPED, never passed. Catch2 v2 has no skip, so under
// ctest (which sets NCO_SKIP_EXIT, see tests/CMakeLists.txt, and runs one test case per process)
// the test case ends the process with that code, which ctest reports as "Skipped". Run by hand, it
// warns and returns. Under CI (CI=true) missing published data is a failure, since CI has ../shared.
#pragma once

#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace nco::test {

enum class Missing { Data, Tool };

inline void skip_test(Missing what, const std::string& reason) {
  const char* ci = std::getenv("CI");
  if (what == Missing::Data && ci && std::string(ci) == "true") FAIL("CI=true, but " << reason);
  if (const char* code = std::getenv("NCO_SKIP_EXIT")) {
    std::printf("SKIPPED: %s\n", reason.c_str());
    std::fflush(stdout);
    std::_Exit(std::atoi(code));
  }
  WARN("SKIPPED: " << reason);
}

}  // namespace nco::test

/// Ends the current test case as skipped (see above).
#define NCO_SKIP(what, reason)                   \
  do {                                           \
    ::nco::test::skip_test((what), (reason));    \
    return;                                      \
  } while (0)
