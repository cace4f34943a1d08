// Model blocks on inputs small enough to compute by hand.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>

#include <cmath>

#include "models/blocks.h"
#include "models/moe.h"

using namespace nco::model;

TEST_CASE("attention: one head, two keys, the mask removes a key") {
  // q = (1, 0); keys (1, 0), (0, 1); values (10, 0), (0, 10); scale 1/sqrt(2).
  const auto q = torch::tensor({1.0f, 0.0f}).view({1, 1, 1, 2});
  const auto k = torch::tensor({1.0f, 0.0f, 0.0f, 1.0f}).view({1, 1, 2, 2});
  const auto v = torch::tensor({10.0f, 0.0f, 0.0f, 10.0f}).view({1, 1, 2, 2});
  const double w0 = std::exp(1 / std::sqrt(2.0)) / (std::exp(1 / std::sqrt(2.0)) + 1);
  const auto out = multi_head_attention(q, k, v);
  CHECK(out[0][0][0].item<double>() == Approx(10 * w0));
  CHECK(out[0][0][1].item<double>() == Approx(10 * (1 - w0)));
  const auto masked = multi_head_attention(q, k, v, additive_mask(torch::tensor({false, true}).view({1, 1, 2})));
  CHECK(masked[0][0][0].item<float>() == 0.0f);
  CHECK(masked[0][0][1].item<float>() == 10.0f);
}

TEST_CASE("heads own consecutive channel blocks") {
  const auto x = torch::arange(8, torch::kFloat32).view({1, 1, 8});
  const auto h = reshape_by_heads(x, 4);  // (1, 4, 1, 2)
  CHECK(h[0][2][0][0].item<float>() == 4.0f);
  CHECK(h[0][2][0][1].item<float>() == 5.0f);
}

TEST_CASE("instance norm normalises each channel over the nodes, and RMS norm each node over its features") {
  // Two nodes, one channel: values 1 and 3 -> mean 2, biased variance 1 -> -1, +1 (eps 1e-5).
  Normalization in(NormKind::Instance, 1);
  const auto y = in(torch::tensor({1.0f, 3.0f}).view({1, 2, 1}));
  CHECK(y[0][0][0].item<double>() == Approx(-1 / std::sqrt(1 + 1e-5)));
  CHECK(y[0][1][0].item<double>() == Approx(1 / std::sqrt(1 + 1e-5)));
  // (3, 4): rms = sqrt(12.5 + 1e-5).
  RmsNorm rms(2);
  const auto r = rms(torch::tensor({3.0f, 4.0f}).view({1, 1, 2}));
  CHECK(r[0][0][0].item<double>() == Approx(3 / std::sqrt(12.5 + 1e-5)));
  CHECK(r[0][0][1].item<double>() == Approx(4 / std::sqrt(12.5 + 1e-5)));
  Normalization none(NormKind::None, 2);
  CHECK(torch::equal(none(torch::ones({1, 1, 2})), torch::ones({1, 1, 2})));
  CHECK(none->parameters().empty());
}

TEST_CASE("MoE: top-2 gates from the clean logits, outputs mixed by them, the aux loss by its formula") {
  torch::NoGradGuard no_grad;
  // 3 Linear experts 2 -> 1 with expert e computing (e + 1) x0; the gate logits are (x0, x1, 0).
  MoE moe(MoEOptions{2, 1, 3, 2, 0, false});
  moe->eval();
  for (auto& p : moe->named_parameters()) {
    if (p.key() == "w_gate") p.value().copy_(torch::tensor({1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}).view({2, 3}));
    const auto& name = p.key();
    for (int e = 0; e < 3; ++e) {
      if (name == "experts." + std::to_string(e) + ".weight") p.value().copy_(torch::tensor({e + 1.0f, 0.0f}).view({1, 2}));
      if (name == "experts." + std::to_string(e) + ".bias") p.value().zero_();
    }
  }
  const auto x = torch::tensor({2.0f, 1.0f, -1.0f, 3.0f, 1.0f, 0.5f}).view({3, 2});
  at::Tensor aux;
  const auto y = moe(x, aux);
  auto pair = [](double a, double b) { return std::exp(a) / (std::exp(a) + std::exp(b)); };
  // token 0: experts 0 (logit 2), 1 (1); token 1: experts 1 (3), 2 (0); token 2: experts 0 (1), 1 (0.5).
  const double g0 = pair(2, 1), g1 = pair(3, 0), g2 = pair(1, 0.5);
  CHECK(y[0][0].item<double>() == Approx(g0 * 1 * 2 + (1 - g0) * 2 * 2));
  CHECK(y[1][0].item<double>() == Approx(g1 * 2 * -1 + (1 - g1) * 3 * -1));
  CHECK(y[2][0].item<double>() == Approx(g2 * 1 * 1 + (1 - g2) * 2 * 1));
  // importance = gate sums per expert, load = tokens per expert; cv^2 = unbiased variance / mean^2.
  auto cv2 = [](std::vector<double> v) {
    double mean = 0, var = 0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean) / static_cast<double>(v.size() - 1);
    return var / (mean * mean + 1e-10);
  };
  const double expected = 1e-3 * (cv2({g0 + g2, (1 - g0) + g1 + (1 - g2), 1 - g1}) + cv2({2, 3, 1}));
  CHECK(aux.item<double>() == Approx(expected).epsilon(1e-5));
}

TEST_CASE("MoE training gating is noisy and differentiable") {
  MoE moe(MoEOptions{4, 4, 4, 2, 8, true});
  moe->train();
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1);
  const auto x = torch::randn({16, 4}, gen);
  at::Tensor aux;
  const auto y = moe(x, aux, gen);
  (y.sum() + aux).backward();
  bool noise_grad = false;
  for (const auto& p : moe->named_parameters()) {
    if (p.key() == "w_noise") noise_grad = p.value().grad().defined() && p.value().grad().abs().sum().item<double>() > 0;
  }
  CHECK(noise_grad);  // the load estimate passes gradients to the noise scale
}

TEST_CASE("MoE balance terms: collected they give the aux loss, and summed over shards the union batch loss and gradient") {
  torch::manual_seed(5);
  MoE moe(MoEOptions{4, 4, 4, 2, 8, true});
  {
    torch::NoGradGuard no_grad;
    for (auto& p : moe->parameters()) p.normal_(0, 0.5);  // non-zero gates, so the balance terms vary
  }
  const auto gate_grad = [&](const std::function<at::Tensor()>& loss) {
    moe->zero_grad();
    const auto l = loss();
    l.backward();
    return std::make_pair(l.item<double>(), moe->named_parameters()["w_gate"].grad().clone());
  };

  SECTION("one call collected: the loss the layer adds itself, bit for bit (training noise included)") {
    moe->train();
    const auto x = torch::randn({12, 4});
    at::Tensor direct;
    auto g1 = at::make_generator<at::CPUGeneratorImpl>(3);
    moe(x, direct, g1);
    std::vector<BalanceTerm> sink;
    collect_balance_terms(*moe, &sink);
    at::Tensor aux;
    auto g2 = at::make_generator<at::CPUGeneratorImpl>(3);
    moe(x, aux, g2);
    collect_balance_terms(*moe, nullptr);
    REQUIRE(sink.size() == 1);
    CHECK_FALSE(aux.defined());  // nothing added while collecting
    CHECK(torch::equal(balance_loss(sink[0].importance, sink[0].load, sink[0].coefficient), direct));
  }

  SECTION("two shards: the sums of their terms give the union batch's loss, and their lifted losses its gradient") {
    moe->eval();  // deterministic gates: the union and the shards see the same ones
    const auto x = torch::randn({10, 4});
    const auto [union_loss, union_grad] = gate_grad([&] {
      at::Tensor aux;
      moe(x, aux);
      return aux;
    });
    REQUIRE(union_loss > 0);
    const auto [shard_loss, shard_grad] = gate_grad([&] {
      std::vector<BalanceTerm> a, b;
      collect_balance_terms(*moe, &a);
      at::Tensor unused;
      moe(x.slice(0, 0, 4), unused);
      collect_balance_terms(*moe, &b);
      moe(x.slice(0, 4, 10), unused);
      collect_balance_terms(*moe, nullptr);
      const auto importance = (a[0].importance + b[0].importance).detach(), load = (a[0].load + b[0].load).detach();
      const auto lifted = [&](const BalanceTerm& t) {
        return balance_loss(t.importance + (importance - t.importance).detach(), t.load + (load - t.load).detach(), t.coefficient);
      };
      return lifted(a[0]) + lifted(b[0]);  // the sum of the shards' losses, as their gradients add up
    });
    CHECK(shard_loss == Approx(2 * union_loss).epsilon(1e-6));  // each shard's value is the batch's
    CHECK(torch::allclose(shard_grad, union_grad, 1e-5, 1e-9));
    CHECK(union_grad.abs().sum().item<double>() > 0);
  }
}
