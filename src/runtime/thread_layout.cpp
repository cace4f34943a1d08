#include "runtime/thread_layout.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace nco::train {

int worker_count(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void set_blas_threads(int threads) {
  // openblas_set_num_threads is exported by libopenblas, which libtorch reaches through
  // libblas.so.3; looked up at run time so that a build against another BLAS still links.
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}

void use_single_threaded_kernels() {
  at::set_num_threads(1);
  set_blas_threads(1);
}

void run_tasks(int64_t tasks, int workers, const std::function<void(int64_t, int)>& task) {
  const int n = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(workers, tasks)));
  std::atomic<int64_t> next{0};
  std::mutex failure_mutex;
  int64_t failed_task = -1;
  std::exception_ptr failure;
  auto work = [&](int worker) {
    for (int64_t i = next++; i < tasks; i = next++) {
      try {
        task(i, worker);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (failed_task < 0 || i < failed_task) {
          failed_task = i;
          failure = std::current_exception();
        }
      }
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < n; ++w) threads.emplace_back(work, w);
  work(0);
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace nco::train
