// Data-parallel training on c10d (Gloo over loopback): two ranks, each rolling out its shard of
// the batch and summing gradients with the other, end with the weights of one process running
// the same two shards, bit for bit; a rank that disappears makes the other fail with a clear
// error within the timeout instead of hanging.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>

#include "core/error.h"
#include "problem/env_config.h"
#include "support/models.h"
#include "support/temp_dir.h"
#include "runtime/distributed.h"
#include "train/train_step.h"
#include "train/trainer.h"

using namespace nco;
using namespace nco::test;

namespace {

// A free loopback port (bound, read back, released; the store then binds it).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  ::close(fd);
  return ntohs(addr.sin_port);
}

// Rank `rank` of 2 on loopback.
train::DistributedOptions loopback(int rank, int port, std::chrono::seconds timeout = std::chrono::seconds(60)) {
  train::DistributedOptions o;
  o.rank = rank;
  o.world = 2;
  o.master_port = port;
  o.timeout = timeout;
  return o;
}

constexpr int kSteps = 3;

// kSteps REINFORCE steps of a small MTPOMO on CVRP20 batches of 6 in 2 shards, from fixed seeds;
// with `communicator` this process runs its rank's shard only. Returns the weights' digest.
std::string train_two_shards(train::Communicator* communicator, const std::string& backbone = "mtpomo") {
  torch::manual_seed(21);  // the same initial weights on every rank (rank 0's are broadcast anyway)
  auto model = model::build_model(small(backbone, "carm"));
  if (communicator) communicator->broadcast_parameters(*model);
  train::TrainConfig tc;
  tc.batch_size = 6;
  tc.lr = 1e-3;
  EnvConfig env;
  env.size = 20;
  env.variants = {Variant::parse("CVRP"), Variant::parse("VRPTW")};
  auto optimizer = train::make_optimizer(tc, *model);
  train::ReinforceStep step(*model, 2, 1, communicator);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(99);
  for (int s = 0; s < kSteps; ++s) {
    const auto batch = train::draw_training_batch(env, tc, tc.batch_size, gen);
    step.run(*optimizer, nullptr, tc, env, batch.instances, gen);
  }
  return train::weights_digest(*model);
}

// Runs `body(rank)` in two child processes; returns their exit codes.
std::vector<int> run_two_ranks(const std::function<int(int)>& body) {
  std::vector<pid_t> pids;
  for (int rank = 0; rank < 2; ++rank) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      int code = 1;
      try {
        code = body(rank);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "rank %d: %s\n", rank, e.what());
        code = 3;
      }
      std::fflush(stderr);
      std::_Exit(code);
    }
    pids.push_back(pid);
  }
  std::vector<int> codes;
  for (const pid_t pid : pids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    codes.push_back(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
  }
  return codes;
}

}  // namespace

TEST_CASE("two ranks on c10d train to the bitwise weights of one process running the same two shards") {
  // MVMoE: the ranks sum their MoE balance terms and agree on the decoding steps; MVMoE-L's also
  // sum the first call's attention outputs for the batch's gate and draw the same branches.
  for (const std::string backbone : {"mtpomo", "mvmoe", "mvmoe_light"}) {
    DYNAMIC_SECTION(backbone) {
      const std::string reference = train_two_shards(nullptr, backbone);
      TempDir dir;
      const int port = free_port();
      const auto codes = run_two_ranks([&](int rank) {
        train::Communicator communicator(loopback(rank, port));
        std::ofstream(dir.file("digest" + std::to_string(rank))) << train_two_shards(&communicator, backbone);
        return 0;
      });
      REQUIRE(codes == std::vector<int>{0, 0});
      for (int rank = 0; rank < 2; ++rank) {
        std::ifstream in(dir.file("digest" + std::to_string(rank)));
        std::string digest;
        in >> digest;
        INFO("rank " << rank);
        CHECK(digest == reference);
      }
    }
  }
}

TEST_CASE("the gradients summed over two ranks are those of one process on the union of their data") {
  TempDir dir;
  const int port = free_port();
  // Each rank: the gradient of a loss on its half of a fixed input; summed over the ranks it must
  // equal the single-process gradient of the whole loss (to 1e-6 relative).
  auto loss_on = [](torch::nn::Linear& net, int64_t begin, int64_t end) {
    torch::manual_seed(5);
    const auto x = torch::randn({8, 16});
    return net->forward(x.slice(0, begin, end)).pow(2).sum();
  };
  torch::manual_seed(4);
  torch::nn::Linear whole(16, 3);
  loss_on(whole, 0, 8).backward();
  const auto want = whole->weight.grad().clone();
  const auto codes = run_two_ranks([&](int rank) {
    train::Communicator communicator(loopback(rank, port));
    torch::manual_seed(100 + rank);  // different initial weights: the broadcast makes them rank 0's
    torch::nn::Linear net(16, 3);
    torch::manual_seed(4);
    torch::nn::Linear rank0_init(16, 3);
    if (rank == 0) {
      torch::NoGradGuard g;
      net->weight.copy_(rank0_init->weight);
      net->bias.copy_(rank0_init->bias);
    }
    communicator.broadcast_parameters(*net);
    loss_on(net, rank * 4, rank * 4 + 4).backward();
    const int64_t bytes = communicator.sum_gradients(*net, 64);  // small buckets: several all-reduces
    if (bytes != (16 * 3 + 3) * 4) return 4;
    const double err = (net->weight.grad() - want).abs().max().item<double>() / want.abs().max().item<double>();
    std::ofstream(dir.file("err" + std::to_string(rank))) << err;
    return err <= 1e-6 ? 0 : 5;
  });
  CHECK(codes == std::vector<int>{0, 0});
}

TEST_CASE("a rank that never arrives makes the other fail with a clear error within the timeout") {
  const int port = free_port();
  const auto start = std::chrono::steady_clock::now();
  TempDir dir;
  const auto codes = run_two_ranks([&](int rank) {
    if (rank == 1) return 0;  // dies before joining
    try {
      train::Communicator communicator(loopback(0, port, std::chrono::seconds(3)));
    } catch (const Error& e) {
      std::ofstream(dir.file("message")) << e.what();
      return 7;
    }
    return 0;
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(codes == std::vector<int>{7, 0});
  std::ifstream in(dir.file("message"));
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(message);
  CHECK(message.find("rank 0 of 2") != std::string::npos);
  CHECK(message.find("could not join the process group within 3 s") != std::string::npos);
  CHECK(seconds < 30);
}
