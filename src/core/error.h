// Error types of nco. Library code throws; only apps/ catch, print one line and exit non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace nco {

/// Base of every error nco reports to a user. The message is complete and names the file,
/// record or key at fault; apps print it as `error: <message>`.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A configuration or command-line problem (unknown key, wrong type, bad value).
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A problem with an input file or its contents (missing, truncated, corrupt, inconsistent, infeasible).
class DataError : public Error {
 public:
  using Error::Error;
};

/// Process exit codes of the apps.
enum ExitCode : int { kExitOk = 0, kExitUsage = 2, kExitData = 3, kExitInternal = 4 };

}  // namespace nco
