#include "runtime/launcher.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "core/error.h"

namespace nco::train {

namespace {

volatile std::sig_atomic_t forwarded_signal = 0;
extern "C" void remember_signal(int sig) { forwarded_signal = sig; }

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "ended";
}

int exit_code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

}  // namespace

int free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw Error(std::string("cannot open a socket: ") + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof addr;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    ::close(fd);
    throw Error(std::string("cannot find a free loopback port: ") + std::strerror(errno));
  }
  ::close(fd);
  return ntohs(addr.sin_port);
}

std::vector<std::string> worker_arguments(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--nproc") {
      const auto end = std::min(args.size(), i + 2);
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i), args.begin() + static_cast<std::ptrdiff_t>(end));
      break;
    }
    if (args[i].rfind("--nproc=", 0) == 0) {
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i));
      break;
    }
  }
  return args;
}

std::string sibling_executable(const std::string& name) {
  char self[4096];
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) throw Error(std::string("cannot find this executable: ") + std::strerror(errno));
  std::string path(self, static_cast<std::size_t>(n));
  path = path.substr(0, path.find_last_of('/') + 1) + name;
  if (::access(path.c_str(), X_OK) != 0) throw Error(path + ": not found next to this executable");
  return path;
}

int launch_local_workers(int nproc, const std::vector<std::string>& argv, int grace_seconds, const std::string& executable) {
  if (nproc < 1) throw ConfigError("--nproc " + std::to_string(nproc) + ": needs at least 1 worker");
  const int port = free_loopback_port();
  struct sigaction action {};
  action.sa_handler = remember_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  std::vector<pid_t> pids;
  for (int rank = 0; rank < nproc; ++rank) {
    const pid_t pid = ::fork();
    if (pid < 0) throw Error(std::string("cannot start worker ") + std::to_string(rank) + ": " + std::strerror(errno));
    if (pid == 0) {
      ::setenv("RANK", std::to_string(rank).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
      ::setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      std::vector<char*> args;
      args.push_back(const_cast<char*>(executable.c_str()));
      for (std::size_t i = 1; i < argv.size(); ++i) args.push_back(const_cast<char*>(argv[i].c_str()));
      args.push_back(nullptr);
      ::execv(executable.c_str(), args.data());
      std::fprintf(stderr, "worker %d: cannot start: %s\n", rank, std::strerror(errno));
      std::_Exit(127);
    }
    pids.push_back(pid);
  }

  int result = 0;
  bool failing = false;
  auto failing_since = std::chrono::steady_clock::now();
  std::vector<bool> running(pids.size(), true);
  std::size_t left = pids.size();
  int forwarded = 0;
  while (left > 0) {
    if (forwarded_signal != 0 && forwarded != forwarded_signal) {
      forwarded = forwarded_signal;
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (running[r]) ::kill(pids[r], forwarded);
      }
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (std::size_t r = 0; r < pids.size(); ++r) {
        if (pids[r] != pid) continue;
        running[r] = false;
        --left;
        if (exit_code(status) != 0 && !failing && forwarded == 0) {
          std::fprintf(stderr, "error: worker %zu of %d %s; stopping the others\n", r, nproc, describe_status(status).c_str());
          result = exit_code(status);
          failing = true;
          failing_since = std::chrono::steady_clock::now();
          for (std::size_t o = 0; o < pids.size(); ++o) {
            if (running[o]) ::kill(pids[o], SIGTERM);
          }
        }
      }
      continue;
    }
    if (failing && std::chrono::steady_clock::now() - failing_since > std::chrono::seconds(grace_seconds)) {
      for (std::size_t o = 0; o < pids.size(); ++o) {
        if (running[o]) ::kill(pids[o], SIGKILL);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Stopped on request (SIGINT/SIGTERM forwarded): the workers saved a checkpoint and exited 128 + signal.
  if (forwarded != 0 && result == 0) result = 128 + forwarded;
  return result;
}

}  // namespace nco::train
