#include "runtime/run_dir.h"

#include <cerrno>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace nco::train {

namespace {

void make_dirs(const std::string& path) {
  std::string partial;
  for (std::size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || (path[i] == '/' && i > 0)) {
      partial = path.substr(0, i);
      if (::mkdir(partial.c_str(), 0777) != 0 && errno != EEXIST) {
        throw Error("run directory " + path + ": cannot create " + partial + ": " + std::strerror(errno));
      }
    }
  }
}

bool is_dir(const std::string& p) {
  struct stat st{};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

}  // namespace

RunDirectory RunDirectory::create(const std::string& path) {
  if (file_exists(path + "/config.resolved.yaml") || at(path).has_checkpoint()) {
    throw ConfigError("run directory " + path + " already holds a run: resume it with --resume " + path +
                      ", or set another run.dir");
  }
  make_dirs(path + "/checkpoints");
  if (::access(path.c_str(), W_OK) != 0) throw Error("run directory " + path + " is not writable");
  return RunDirectory(path);
}

RunDirectory RunDirectory::existing(const std::string& path) {
  if (!is_dir(path)) throw ConfigError("--resume " + path + ": no such run directory");
  RunDirectory dir(path);
  if (!file_exists(dir.config())) throw ConfigError("--resume " + path + ": not a run directory (no config.resolved.yaml)");
  if (!dir.has_checkpoint()) {
    throw ConfigError("--resume " + path + ": the run has no checkpoint yet (checkpoints/last.pt); start it again");
  }
  return dir;
}

bool RunDirectory::has_checkpoint() const { return file_exists(last_checkpoint()) || file_exists(previous_checkpoint()); }

std::string RunDirectory::epoch_checkpoint(int64_t epoch) const {
  return file("checkpoints/epoch-" + std::to_string(epoch) + ".pt");
}

}  // namespace nco::train
