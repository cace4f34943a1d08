// Running the apps as a user does, for the CLI tests: a command line through the shell, its exit
// code and output; the built binaries; the one-line error contract.
#pragma once

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace nco::test {

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr
  std::string last_line() const {
    auto end = output.find_last_not_of('\n');
    auto start = output.rfind('\n', end);
    return output.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1);
  }
};

inline Result run(const std::string& command) {
  Result r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string bin(const std::string& app) { return std::string(NCO_BIN_DIR) + "/" + app; }

inline bool python_has(const std::string& module) { return run("/usr/bin/python3 -c 'import " + module + "'").code == 0; }

// A bad-input run: the expected exit code and exactly one line, starting with "error: ".
inline void check_error(const Result& r, int code, const std::string& needle) {
  INFO(r.output);
  CHECK(r.code == code);
  CHECK(r.output.rfind("error: ", 0) == 0);
  CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
  CHECK(r.output.find(needle) != std::string::npos);
}

}  // namespace nco::test
