#include "bench/op_profiler.h"

#include <ATen/record_function.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>

#include "core/error.h"

namespace nco::train {

namespace {

using Clock = std::chrono::steady_clock;

struct Frame {
  Clock::time_point start;
  double child_seconds = 0;
};

std::mutex table_mutex;
std::map<std::string, OpTime> totals;
std::atomic<bool> profiler_live{false};
thread_local std::vector<Frame> stack;

std::unique_ptr<at::ObserverContext> on_enter(const at::RecordFunction&) {
  stack.push_back({Clock::now(), 0.0});
  return nullptr;
}

void on_exit(const at::RecordFunction& fn, at::ObserverContext*) {
  if (stack.empty()) return;  // entered before the profiler started
  const Frame frame = stack.back();
  stack.pop_back();
  const double inclusive = std::chrono::duration<double>(Clock::now() - frame.start).count();
  if (!stack.empty()) stack.back().child_seconds += inclusive;
  const std::lock_guard<std::mutex> lock(table_mutex);
  OpTime& t = totals[fn.name()];
  t.calls += 1;
  t.self_seconds += inclusive - frame.child_seconds;
}

}  // namespace

OpProfiler::OpProfiler() {
  if (profiler_live.exchange(true)) throw Error("OpProfiler: another profiler is already live");
  const std::lock_guard<std::mutex> lock(table_mutex);
  totals.clear();
  handle_ = at::addGlobalCallback(at::RecordFunctionCallback(on_enter, on_exit).scopes({at::RecordScope::FUNCTION}));
}

OpProfiler::~OpProfiler() {
  at::removeCallback(handle_);
  profiler_live = false;
}

namespace {

void sort_by_self_time(std::vector<OpTime>& ops) {
  std::sort(ops.begin(), ops.end(), [](const OpTime& a, const OpTime& b) { return a.self_seconds > b.self_seconds; });
}

}  // namespace

std::vector<OpTime> combine_profiles(const std::vector<OpTime>& a, const std::vector<OpTime>& b, int sign) {
  std::map<std::string, OpTime> sum;
  for (const auto& o : a) sum[o.name] = o;
  for (const auto& o : b) {
    OpTime& t = sum[o.name];
    t.name = o.name;
    t.calls += sign * o.calls;
    t.self_seconds += sign * o.self_seconds;
  }
  std::vector<OpTime> out;
  for (const auto& [name, t] : sum) {
    if (t.calls != 0) out.push_back(t);
  }
  sort_by_self_time(out);
  return out;
}

std::vector<OpTime> OpProfiler::table() const {
  std::vector<OpTime> out;
  {
    const std::lock_guard<std::mutex> lock(table_mutex);
    for (const auto& [name, t] : totals) {
      out.push_back(t);
      out.back().name = name;
    }
  }
  sort_by_self_time(out);
  return out;
}

}  // namespace nco::train
