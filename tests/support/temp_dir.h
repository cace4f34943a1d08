// A scratch directory for one test, removed afterwards.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace nco::test {

class TempDir {
 public:
  TempDir() {
    std::string pattern = "/tmp/nco_test_XXXXXX";
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;  // best effort: a test's scratch folder is no reason to fail it
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string write(const std::string& name, const std::string& contents) const {
    std::ofstream(file(name), std::ios::binary) << contents;
    return file(name);
  }

 private:
  std::string path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Path of a bundled test data file.
inline std::string data_file(const std::string& relative) { return std::string(NCO_TEST_DATA_DIR) + "/" + relative; }

/// The shared published-data folder: $NCO_SHARED_DIR, else the build's NCO_SHARED_DIR (may not
/// exist on a user's machine; tests that need it skip, see support/skip.h).
inline std::string shared_dir() {
  const char* env = std::getenv("NCO_SHARED_DIR");
  return env && *env ? env : NCO_SHARED_DIR;
}

/// Path inside the shared published-data folder.
inline std::string shared_file(const std::string& relative) { return shared_dir() + "/" + relative; }

}  // namespace nco::test
