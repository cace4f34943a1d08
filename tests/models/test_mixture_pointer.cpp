// The one-pass mixture pointer (models/mixture_pointer.h) against the tensor operations it
// replaces: the same probabilities and the same gradients, bit for bit, at the decoder's shapes,
// with both mask kinds, top 1 and top 2, with and without autograd; top 3 takes the tensor
// operations. And the batched product the mixture's scores come from, under autograd.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/autograd.h>
#include <c10/core/InferenceMode.h>

#include "models/batched_gemm.h"
#include "models/blocks.h"
#include "models/glimpse.h"
#include "models/mixture_pointer.h"
#include "support/skip.h"

using namespace nco;

namespace {

struct MixtureInputs {
  at::Tensor per_expert, gates, allowed;
};

MixtureInputs mixture_inputs(uint64_t seed, int64_t b, int64_t p, int64_t m, int64_t experts, int64_t k) {
  torch::manual_seed(seed);
  const auto logits = torch::randn({b * p, experts});
  const auto [values, indices] = logits.topk(k, 1);
  auto gates = torch::zeros_like(logits).scatter(1, indices, torch::softmax(values, 1)).view({b, p, experts});
  auto allowed = torch::rand({b, p, m}) > 0.4;
  allowed.select(2, 0).fill_(true);
  return {(torch::randn({b, p, experts * m}) * 20).requires_grad_(true), gates.requires_grad_(true), allowed};
}

model::NodeMask mask_of(const at::Tensor& allowed, bool boolean) {
  return boolean ? model::NodeMask::of(allowed) : model::NodeMask::of(model::additive_mask(allowed));
}

}  // namespace

TEST_CASE("the one-pass mixture pointer gives the tensor operations' bits, forward and backward") {
  // Where the pointer's own one-pass kernels give torch's bits, the mixture's must too.
  if (!model::pointer_uses_fused_forward()) NCO_SKIP(test::Missing::Tool, "the one-pass pointer does not match torch here");
  REQUIRE(model::mixture_pointer_uses_fused());
  const int64_t d = 128;
  for (const int64_t n : {1, 7, 16, 50, 100}) {
    for (const int64_t k : {1, 2}) {
      for (const bool boolean : {true, false}) {
        INFO("n " << n << ", top " << k << (boolean ? ", bool mask" : ", additive mask"));
        const auto in = mixture_inputs(static_cast<uint64_t>(n * 10 + k), 3, n, n + 1, 4, k);
        const auto mask = mask_of(in.allowed, boolean);
        const auto expected = model::plain_mixture_pointer_probs(in.per_expert, in.gates, mask.additive, 10.0, d);
        const auto got = model::mixture_pointer_probs(in.per_expert, in.gates, mask, 10.0, d, k);
        REQUIRE(got.grad_fn() != nullptr);
        CHECK(torch::equal(got, expected));
        CHECK((got.masked_select(~in.allowed) == 0).all().item<bool>());
        const auto grad = torch::randn(expected.sizes());
        const auto ge = torch::autograd::grad({expected}, {in.per_expert, in.gates}, {grad});
        const auto gg = torch::autograd::grad({got}, {in.per_expert, in.gates}, {grad});
        CHECK(torch::equal(gg[0], ge[0]));
        CHECK(torch::equal(gg[1], ge[1]));
      }
    }
  }
}

TEST_CASE("the mixture pointer without autograd, with operands that do not fit, and with more than two experts per row") {
  const auto in = mixture_inputs(5, 2, 20, 21, 4, 2);
  const auto mask = mask_of(in.allowed, true);
  {
    const torch::NoGradGuard no_grad;
    const auto got = model::mixture_pointer_probs(in.per_expert, in.gates, mask, 10.0, 128, 2);
    CHECK(got.grad_fn() == nullptr);
    CHECK(torch::equal(got, model::plain_mixture_pointer_probs(in.per_expert, in.gates, mask.additive, 10.0, 128)));
  }
  // Operands that do not fit together: the tensor operations' own error, not the kernel's reads.
  CHECK_THROWS(model::mixture_pointer_probs(in.per_expert, in.gates.narrow(1, 0, 19), mask, 10.0, 128, 2));
  CHECK_THROWS(model::mixture_pointer_probs(in.per_expert.narrow(2, 0, 80), in.gates, mask, 10.0, 128, 2));
  // Three nonzero gates: the sum's order matters, so the tensor operations run (their graph shows it).
  const auto three = mixture_inputs(6, 2, 20, 21, 4, 3);
  const auto got = model::mixture_pointer_probs(three.per_expert, three.gates, mask, 10.0, 128, 3);
  CHECK(std::string(got.grad_fn()->name()).find("Softmax") != std::string::npos);
  CHECK(torch::equal(got, model::plain_mixture_pointer_probs(three.per_expert, three.gates, mask.additive, 10.0, 128)));
}

TEST_CASE("the tracked batched product gives torch::bmm's bits, forward and backward") {
  torch::manual_seed(11);
  for (const int64_t n : {20, 50}) {
    INFO("n " << n);
    const auto a = torch::randn({4, n, 128}).requires_grad_(true);
    const auto b = torch::randn({4, 128, 4 * (n + 1)}).requires_grad_(true);
    const auto grad = torch::randn({4, n, 4 * (n + 1)});
    const auto expected = torch::bmm(a, b);
    const auto got = model::tracked_batched_matmul(a, b);
    REQUIRE(got.grad_fn() != nullptr);
    CHECK(torch::equal(got, expected));
    const auto ge = torch::autograd::grad({expected}, {a, b}, {grad});
    const auto gg = torch::autograd::grad({got}, {a, b}, {grad});
    CHECK(torch::equal(gg[0], ge[0]));
    CHECK(torch::equal(gg[1], ge[1]));
  }
  // One operand without a gradient: only the other's.
  const auto a = torch::randn({2, 20, 64}).requires_grad_(true);
  const auto b = torch::randn({2, 64, 84});
  const auto g = torch::autograd::grad({model::tracked_batched_matmul(a, b).sum()}, {a});
  CHECK(torch::equal(g[0], torch::autograd::grad({torch::bmm(a, b).sum()}, {a})[0]));
}

TEST_CASE("the mixture pointer's probe may run first inside inference mode, where the tracked product is bmm") {
  // ctest runs each test case in a process of its own, so here the probe runs under the guard.
  const auto in = mixture_inputs(7, 2, 10, 11, 4, 2);
  const auto mask = mask_of(in.allowed, true);
  const c10::InferenceMode inference;
  const auto a = torch::randn({2, 10, 64}), b = torch::randn({2, 64, 44});
  CHECK(torch::equal(model::tracked_batched_matmul(a, b), torch::bmm(a, b)));
  CHECK(torch::equal(model::mixture_pointer_probs(in.per_expert, in.gates, mask, 10.0, 128, 2),
                     model::plain_mixture_pointer_probs(in.per_expert, in.gates, mask.additive, 10.0, 128)));
}
