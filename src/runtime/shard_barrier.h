// The meeting point of the shard threads of one batch (a training step's shards, MVMoE-L's
// evaluation shards): the last to arrive runs the work that needs every shard; a failing shard
// abandons the barrier, and the others then throw ShardAbandoned instead of waiting forever.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

#include "core/error.h"

namespace nco::train {

// What a shard thread throws when another shard failed while it waited.
class ShardAbandoned : public Error {
 public:
  ShardAbandoned() : Error("another shard of the step failed") {}
};

// A barrier for the shard threads of one step: the last to arrive runs `completion` (the work
// that needs every shard) before all go on. A failing shard abandons it, releasing the others.
class ShardBarrier {
 public:
  explicit ShardBarrier(int parties) : parties_(parties) {}
  void arrive_and_wait(const std::function<void()>& completion) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (broken_) throw ShardAbandoned();
    const int64_t generation = generation_;
    if (++arrived_ == parties_) {
      completion();  // a throw here is this thread's failure; it abandons the barrier
      arrived_ = 0;
      ++generation_;
      released_.notify_all();
      return;
    }
    released_.wait(lock, [&] { return generation_ != generation || broken_; });
    if (generation_ == generation) throw ShardAbandoned();
  }
  void abandon() {
    const std::lock_guard<std::mutex> lock(mutex_);
    broken_ = true;
    released_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable released_;
  int parties_, arrived_ = 0;
  int64_t generation_ = 0;
  bool broken_ = false;
};

}  // namespace nco::train
