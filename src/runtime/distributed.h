// Data-parallel training across processes on torch's own collective engine (c10d, Gloo backend,
// rendezvous through a TCPStore that rank 0 hosts). One rank per shard of the training batch
// (train_step.h): every rank draws the same batch from the run's generator and rolls out its own
// shard; the shards' gradients are summed across ranks. The numbers are then those of a single
// process running the same number of shards.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <torch/nn/module.h>

namespace c10d {
class ProcessGroup;
}

namespace nco::train {

struct DistributedOptions {
  int rank = 0, world = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  /// How long a collective or the rendezvous may wait for the other ranks before failing.
  std::chrono::milliseconds timeout{std::chrono::seconds(120)};
};

/// torchrun's variables: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (absent: one process).
/// Throws ConfigError naming the variable that is malformed or out of range.
DistributedOptions distributed_from_environment();

/// A process group of `world` ranks. Every call is collective: every rank must make it, in the
/// same order. A rank that dies or stalls makes the others fail within the timeout with an
/// Error naming the operation.
class Communicator {
 public:
  /// Rendezvous of all ranks (rank 0 hosts the store). Throws Error on timeout.
  explicit Communicator(const DistributedOptions& options);
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return options_.rank; }
  int world() const { return options_.world; }

  /// Rank 0's parameters and buffers to every rank.
  void broadcast_parameters(torch::nn::Module& module);
  /// Sums every parameter's gradient over the ranks (undefined gradients count as zeros, so
  /// every rank sends the same buckets), in flat buckets of at most `bucket_bytes`, in rank
  /// order (see ordered_sum). Returns the bytes of one rank's gradients.
  int64_t sum_gradients(torch::nn::Module& module, int64_t bucket_bytes = 25 << 20);
  /// Sums host values over the ranks, in rank order (metrics).
  std::vector<double> sum(const std::vector<double>& values);
  /// Sums a tensor over the ranks (a copy; the input is left as it is).
  at::Tensor sum_tensor(const at::Tensor& t);
  /// The largest of the ranks' values (the decoding steps shards keep in lockstep to).
  int64_t max(int64_t value);
  /// Waits for every rank, up to `timeout` (one rank validating while the others wait).
  void barrier(std::chrono::milliseconds timeout);

 private:
  void wait(const std::string& what, const std::function<void()>& op);
  /// Every rank's `t` summed in rank order, on every rank: ((t0 + t1) + t2) + ..., the order in
  /// which one process adds its shards, so W ranks give its bits exactly. Two ranks all-reduce;
  /// more all-gather (W times the bytes) and add locally.
  at::Tensor ordered_sum(const at::Tensor& t, const std::string& what);
  DistributedOptions options_;
  c10::intrusive_ptr<c10d::ProcessGroup> group_;
};

}  // namespace nco::train
