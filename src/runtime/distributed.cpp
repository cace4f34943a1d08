#include "runtime/distributed.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>

#include <cstdlib>

#include "core/error.h"
#include "core/strings.h"

namespace nco::train {

namespace {

int env_int(const char* name, int fallback, int lo, int hi) {
  const char* v = std::getenv(name);
  if (!v) return fallback;
  const auto parsed = parse_int(v);
  if (!parsed || *parsed < lo || *parsed > hi) {
    throw ConfigError(std::string("environment variable ") + name + "='" + v + "': expected an integer in [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(*parsed);
}

}  // namespace

DistributedOptions distributed_from_environment() {
  DistributedOptions o;
  o.world = env_int("WORLD_SIZE", 1, 1, 1 << 16);
  o.rank = env_int("RANK", 0, 0, o.world - 1);
  if (const char* addr = std::getenv("MASTER_ADDR")) o.master_addr = addr;
  o.master_port = env_int("MASTER_PORT", o.master_port, 1, 65535);
  return o;
}

Communicator::Communicator(const DistributedOptions& options) : options_(options) {
  const std::string where = "rank " + std::to_string(options.rank) + " of " + std::to_string(options.world) + " (" +
                            options.master_addr + ":" + std::to_string(options.master_port) + ")";
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<std::uint16_t>(options.master_port);
    store_options.isServer = options.rank == 0;
    store_options.numWorkers = static_cast<std::size_t>(options.world);
    store_options.timeout = options.timeout;
    auto store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, store_options);
    auto gloo = c10d::ProcessGroupGloo::Options::create(options.timeout);
    gloo->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(options.master_addr));
    gloo->threads = 1;
    group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store, options.rank, options.world, gloo);
  } catch (const std::exception& e) {
    throw Error(where + ": could not join the process group within " + std::to_string(options.timeout.count() / 1000) +
                " s: " + e.what());
  }
}

Communicator::~Communicator() = default;

void Communicator::wait(const std::string& what, const std::function<void()>& op) {
  try {
    op();
  } catch (const std::exception& e) {
    throw Error("rank " + std::to_string(rank()) + " of " + std::to_string(world()) + ": " + what +
                " failed (another rank died, stalled past " + std::to_string(options_.timeout.count() / 1000) +
                " s, or left): " + e.what());
  }
}

at::Tensor Communicator::ordered_sum(const at::Tensor& t, const std::string& what) {
  std::vector<at::Tensor> one{t.contiguous()};
  if (world() <= 2) {
    // a + b is b + a: the ring's sum is the rank-order sum, bitwise.
    wait(what, [&] { group_->allreduce(one)->wait(options_.timeout); });
    return one[0];
  }
  // More ranks: every rank gathers every contribution and adds them in rank order, as one
  // process adds its shards, so the result is the same bits on every layout.
  std::vector<std::vector<at::Tensor>> all(1);
  for (int r = 0; r < world(); ++r) all[0].push_back(torch::empty_like(one[0]));
  wait(what, [&] { group_->allgather(all, one)->wait(options_.timeout); });
  auto sum = all[0][0].clone();
  for (int r = 1; r < world(); ++r) sum.add_(all[0][static_cast<std::size_t>(r)]);
  return sum;
}

void Communicator::broadcast_parameters(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<at::Tensor> tensors;
  for (auto& p : module.parameters()) tensors.push_back(p);
  for (auto& b : module.buffers()) tensors.push_back(b);
  for (auto& t : tensors) {
    std::vector<at::Tensor> one{t};
    wait("broadcasting the parameters", [&] { group_->broadcast(one)->wait(options_.timeout); });
  }
}

int64_t Communicator::sum_gradients(torch::nn::Module& module, int64_t bucket_bytes) {
  torch::NoGradGuard no_grad;
  auto params = module.parameters();
  for (auto& p : params) {
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
  }
  int64_t total = 0;
  std::size_t first = 0;
  while (first < params.size()) {
    // A bucket: consecutive gradients up to bucket_bytes (at least one), flattened, summed, put back.
    std::size_t last = first;
    int64_t bytes = 0;
    do {
      bytes += params[last].grad().numel() * static_cast<int64_t>(sizeof(float));
      ++last;
    } while (last < params.size() && bytes + params[last].grad().numel() * static_cast<int64_t>(sizeof(float)) <= bucket_bytes);
    std::vector<at::Tensor> grads;
    for (std::size_t i = first; i < last; ++i) grads.push_back(params[i].grad().reshape({-1}));
    const auto flat = ordered_sum(torch::cat(grads), "summing the gradients");
    int64_t offset = 0;
    for (std::size_t i = first; i < last; ++i) {
      auto& g = params[i].mutable_grad();
      g.copy_(flat.slice(0, offset, offset + g.numel()).view_as(g));
      offset += g.numel();
    }
    total += bytes;
    first = last;
  }
  return total;
}

std::vector<double> Communicator::sum(const std::vector<double>& values) {
  const auto c = ordered_sum(torch::tensor(values, torch::kFloat64), "summing metrics").contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

at::Tensor Communicator::sum_tensor(const at::Tensor& t) { return ordered_sum(t.detach().clone(), "summing a tensor"); }

int64_t Communicator::max(int64_t value) {
  auto mine = torch::zeros({options_.world}, torch::kFloat64);
  mine[options_.rank] = static_cast<double>(value);
  return static_cast<int64_t>(ordered_sum(mine, "agreeing on the decoding steps").max().item<double>());
}

void Communicator::barrier(std::chrono::milliseconds timeout) {
  c10d::BarrierOptions o;
  o.timeout = timeout;
  wait("waiting for the other ranks", [&] { group_->barrier(o)->wait(timeout); });
}

}  // namespace nco::train
