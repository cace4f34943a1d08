#include "solver/solve_set.h"

#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "core/error.h"

namespace nco::solver {

std::vector<SearchResult> solve_set(const InstanceSet& set, const SetSearch& how,
                                    const std::vector<std::vector<int>>& initial) {
  if (!initial.empty() && static_cast<int64_t>(initial.size()) != set.num) {
    throw DataError(set.source + ": " + std::to_string(initial.size()) + " initial solutions for " +
                    std::to_string(set.num) + " instances");
  }
  // Unservable customers are reported before any work starts, for the first such instance.
  for (int64_t i = 0; i < set.num; ++i) require_servable(Problem::from_set(set, i));

  std::vector<SearchResult> results(static_cast<std::size_t>(set.num));
  std::atomic<int64_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  int64_t done = 0;
  std::exception_ptr error;
  auto work = [&] {
    for (;;) {
      const int64_t i = next.fetch_add(1);
      if (i >= set.num || failed.load()) return;
      try {
        const Problem problem = Problem::from_set(set, i, how.cost_rounding_scale);
        SearchOptions options = how.options;
        options.seed = how.options.seed + static_cast<uint64_t>(how.first_index + i);
        SearchResult result;
        if (initial.empty()) {
          result = search(problem, options);
        } else {
          const Solution start = Solution::from_tour(problem, initial[static_cast<std::size_t>(i)]);
          result = search(problem, options, &start);
        }
        std::lock_guard<std::mutex> lock(mutex);
        results[static_cast<std::size_t>(i)] = std::move(result);
        ++done;
        if (how.on_solved) how.on_solved(done, i, results[static_cast<std::size_t>(i)]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  const int workers = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(how.jobs, set.num)));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return results;
}

}  // namespace nco::solver
