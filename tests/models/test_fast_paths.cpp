// What the performance work may not change: the batched product and the glimpse give torch's
// bits, the recomputing glimpse's gradients equal the plain autograd path's (and finite
// differences), keeping its activations instead of recomputing them changes no bit, evaluation gives the same scores on any number of
// workers and task cuts, a sharded training step gives the same weights on any number of
// workers, replicas copy a model without disturbing the default generator, and the FLOP counter
// counts products from their shapes.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>
#include <torch/nn/module.h>
#include <torch/autograd.h>

#include <atomic>
#include <functional>
#include <optional>
#include <stdexcept>

#include "core/error.h"
#include "envs/generator.h"
#include "models/decoder.h"
#include "models/batched_gemm.h"
#include "models/blocked_decoder.h"
#include "models/fast_decoder.h"
#include "models/blocks.h"
#include "models/glimpse.h"
#include "models/kernels/masked_softmax.h"
#include "models/model.h"
#include "models/policy.h"
#include "models/saved_activations.h"
#include "support/gradients.h"
#include "support/models.h"
#include "support/temp_dir.h"
#include "bench/flop_counter.h"
#include "eval/evaluator.h"
#include "config/run_config.h"
#include "runtime/thread_layout.h"
#include "config/train_config.h"
#include "train/train_step.h"
#include "train/trainer.h"

using namespace nco;
using namespace nco::test;

namespace {

struct GlimpseInputs {
  at::Tensor q, k, v, mask;
};

// Random glimpse inputs with some keys hidden per row (never all of a row).
GlimpseInputs glimpse_inputs(torch::Dtype dtype, int64_t b, int64_t h, int64_t p, int64_t m, int64_t d) {
  torch::manual_seed(7);
  const auto opts = torch::TensorOptions().dtype(dtype);
  GlimpseInputs in;
  in.q = torch::randn({b, h, p, d}, opts).requires_grad_(true);
  in.k = torch::randn({b, h, m, d}, opts).requires_grad_(true);
  in.v = torch::randn({b, h, m, d}, opts).requires_grad_(true);
  auto allowed = torch::rand({b, p, m}) > 0.3;
  allowed.select(2, 0).fill_(true);
  in.mask = torch::zeros({b, p, m}, opts).masked_fill_(~allowed, -INFINITY);
  return in;
}

std::vector<at::Tensor> grads_of(const at::Tensor& out, const GlimpseInputs& in, const at::Tensor& weights) {
  return torch::autograd::grad({(out * weights).sum()}, {in.q, in.k, in.v});
}

}  // namespace

TEST_CASE("batched_matmul gives torch::bmm's bits, and falls back where its path does not apply") {
  torch::manual_seed(1);
  struct Shape {
    int64_t n, r, k, c;
  };
  // The decoder's glimpse products at N = 50 and 1000, odd sizes, and sizes ATen multiplies
  // without BLAS (r k c < 400) or that BLAS sees as vectors.
  for (const Shape s : {Shape{640, 50, 16, 51}, Shape{640, 50, 51, 16}, Shape{3, 1000, 16, 1001}, Shape{5, 7, 3, 9},
                        Shape{4, 3, 5, 6}, Shape{2, 1, 16, 51}, Shape{2, 50, 16, 1}}) {
    const auto a = torch::randn({s.n, s.r, s.k}), b = torch::randn({s.n, s.k, s.c});
    INFO(s.n << "x" << s.r << "x" << s.k << "x" << s.c);
    CHECK(torch::equal(model::batched_matmul(a, b), torch::bmm(a, b)));
  }
  const auto a = torch::randn({4, 20, 16}), b = torch::randn({4, 20, 16});
  CHECK(torch::equal(model::batched_matmul(a, b.transpose(1, 2)), torch::bmm(a, b.transpose(1, 2))));  // strided
  // Transposed operands are read in place; their product equals torch's to round-off.
  const auto at = torch::randn({4, 16, 20}).transpose(1, 2), bt = torch::randn({4, 30, 16}).transpose(1, 2);
  CHECK(torch::allclose(model::batched_matmul_any(at, bt), torch::bmm(at, bt), 1e-5, 1e-6));
  CHECK(torch::allclose(model::batched_matmul_any(at.contiguous(), bt), torch::bmm(at, bt), 1e-5, 1e-6));
  CHECK(torch::allclose(model::batched_matmul_any(at, bt.contiguous()), torch::bmm(at, bt), 1e-5, 1e-6));
  const auto w = torch::randn({4, 16, 20}, torch::requires_grad());
  const auto recorded = model::batched_matmul(a, w);  // autograd: torch's own op, with its graph
  CHECK(recorded.requires_grad());
  CHECK(torch::equal(recorded, torch::bmm(a, w)));
}

TEST_CASE("the blocked glimpse: blocks of rows, and the unblocked path's bits") {
  // As every nco program runs its kernels: a multi-threaded BLAS splits a product's rows between
  // its threads at offsets of its own, and the bits with them.
  train::use_single_threaded_kernels();
  CHECK(model::glimpse_uses_blocked_forward());  // the probe passed with this BLAS
  CHECK(model::decoder_block_rows(50, 51, 16384) == 50);     // all rows at once
  CHECK(model::decoder_block_rows(1000, 1001, 16384) == 48);  // at least 48 rows
  CHECK(model::decoder_block_rows(1000, 101, 16384) == 144);  // 162 rows fit: whole 48s
  CHECK(model::decoder_block_rows(100, 101, 16384) == 100);
  torch::NoGradGuard no_grad;
  struct Shape {
    int64_t b, h, p, m, floats;
  };
  // Whole blocks, blocks and a rest of 1 (97 = 2 x 48 + 1) or 4 rows, N = 20 to 1000.
  for (const Shape s : {Shape{3, 8, 20, 21, 0}, Shape{2, 8, 50, 51, 0}, Shape{2, 8, 50, 51, 300}, Shape{1, 8, 97, 98, 300},
                        Shape{1, 8, 100, 101, 1000}, Shape{1, 4, 300, 301, 0}, Shape{1, 2, 1000, 1001, 0}}) {
    auto in = glimpse_inputs(torch::kFloat32, s.b, s.h, s.p, s.m, 16);
    const auto q = in.q.detach().transpose(1, 2).contiguous().transpose(1, 2);  // reshape_by_heads' strides
    const auto keys = model::prepare_glimpse_keys(in.k.detach(), in.v.detach());
    const auto blocked = model::blocked_glimpse(q, keys.keys_t, keys.values, in.mask, s.floats);
    const auto plain = model::multi_head_attention(q, in.k.detach(), in.v.detach(), in.mask);
    INFO(s.b << "x" << s.h << "x" << s.p << "x" << s.m << " block floats " << s.floats << ": max difference "
                 << (blocked - plain).abs().max().item<double>());
    REQUIRE(blocked.defined());
    CHECK(torch::equal(blocked, plain));
    // What the decoder calls, blocked (the probe passed) and unblocked.
    CHECK(torch::equal(model::glimpse(q, keys, in.mask), plain));
    CHECK(torch::equal(model::glimpse(q, keys, model::NodeMask::of(in.mask), model::DecoderArithmetic::Reference), plain));
  }
  // Inputs it does not take: keys of another batch or head count, a float64 mask.
  const auto in = glimpse_inputs(torch::kFloat32, 2, 8, 20, 21, 16);
  const auto keys = model::prepare_glimpse_keys(in.k.detach(), in.v.detach());
  CHECK_FALSE(model::blocked_glimpse(in.q.detach().narrow(0, 0, 1), keys.keys_t, keys.values, in.mask.narrow(0, 0, 1)).defined());
  CHECK_FALSE(model::blocked_glimpse(in.q.detach().narrow(1, 0, 4), keys.keys_t, keys.values, in.mask).defined());
  CHECK_FALSE(model::blocked_glimpse(in.q.detach(), keys.keys_t, keys.values, in.mask.to(torch::kFloat64)).defined());
}

TEST_CASE("the one-pass pointer gives the plain pointer's bits") {
  train::use_single_threaded_kernels();
  CHECK(model::pointer_uses_fused_forward());  // the probe passed with this BLAS and torch
  torch::NoGradGuard no_grad;
  torch::manual_seed(3);
  struct Shape {
    int64_t b, p, m;
  };
  for (const Shape s : {Shape{3, 20, 21}, Shape{4, 50, 51}, Shape{1, 97, 98}, Shape{2, 100, 101}, Shape{1, 300, 301},
                        Shape{1, 1000, 1001}, Shape{5, 1, 2}}) {
    const auto state = torch::randn({s.b, s.p, 128}) * 3;
    const auto encoded = torch::randn({s.b, s.m, 128});
    auto allowed = torch::rand({s.b, s.p, s.m}) > 0.4;
    allowed.select(2, 0).fill_(true);
    const auto mask = model::additive_mask(allowed);
    const auto keys = encoded.transpose(1, 2);
    const auto plain = torch::softmax(10.0 * torch::tanh(torch::bmm(state, keys) / std::sqrt(128.0)) + mask, 2);
    INFO(s.b << "x" << s.p << "x" << s.m);
    const auto fused = model::fused_pointer(state, keys, mask, 10.0);
    // One row per instance is a vector product, which BLAS is not handed: not this path's.
    REQUIRE(fused.defined() == (s.p > 1));
    if (fused.defined()) CHECK(torch::equal(fused, plain));
    CHECK(torch::equal(model::pointer_probs(state, keys, allowed, 10.0), plain));  // what the decoder calls
    // Keys laid out (B, d, M) contiguous, as an instance-normalised encoder leaves them.
    const auto keys_rows = keys.contiguous();
    const auto fused_rows = model::fused_pointer(state, keys_rows, mask, 10.0);
    REQUIRE(fused_rows.defined() == (s.p > 1));
    if (fused_rows.defined()) CHECK(torch::equal(fused_rows, plain));
  }
  // Layouts it does not take (an RL4CO-style strided slice, a strided state).
  const auto state = torch::randn({2, 50, 128}), mask = torch::zeros({2, 50, 51});
  CHECK_FALSE(model::fused_pointer(torch::randn({2, 128, 50}).transpose(1, 2), torch::randn({2, 128, 51}), mask, 10.0).defined());
  CHECK_FALSE(model::fused_pointer(state, torch::randn({2, 51, 384}).narrow(2, 256, 128).transpose(1, 2), mask, 10.0).defined());
}

TEST_CASE("the training pointer's one-pass forward and backward give the plain operations' bits") {
  train::use_single_threaded_kernels();
  CHECK(model::pointer_uses_fused_training());  // the probe passed with this BLAS and torch
  torch::NoGradGuard no_grad;
  torch::manual_seed(4);
  struct Shape {
    int64_t b, p, m;
  };
  for (const Shape s : {Shape{3, 20, 21}, Shape{4, 50, 51}, Shape{1, 97, 98}, Shape{2, 100, 101}, Shape{1, 1000, 1001}}) {
    const int64_t d = 128;
    const auto state = torch::randn({s.b, s.p, d}) * 3;
    const auto keys = torch::randn({s.b, s.m, d}).transpose(1, 2);
    const auto bias = torch::randn({s.b, 1, s.m});
    auto allowed = torch::rand({s.b, s.p, s.m}) > 0.4;
    allowed.select(2, 0).fill_(true);
    allowed[0][0].fill_(false);
    allowed[0][0][s.m - 1] = true;  // a row with a single allowed node
    const auto mask = model::additive_mask(allowed);
    INFO(s.b << "x" << s.p << "x" << s.m);
    for (const bool biased : {false, true}) {
      // The plain training forward: (state keys [+ bias]) / sqrt(d), tanh, clip, mask, softmax.
      const auto products = torch::bmm(state, keys);
      const auto t = torch::tanh((biased ? products + bias : products) / std::sqrt(static_cast<double>(d)));
      const auto probs = torch::softmax(10.0 * t + mask, 2);
      const auto fused = model::fused_pointer_saving(state, keys, biased ? bias : at::Tensor(), mask, 10.0, true);
      REQUIRE(fused.probs.defined());
      CHECK(torch::equal(fused.probs, probs));
      CHECK(torch::equal(fused.tanh, t));
      CHECK_FALSE(model::fused_pointer_saving(state, keys, bias, mask, 10.0, false).tanh.defined());
      // The plain backward chain from the probabilities' gradient to the raw scores'.
      const auto grad = torch::randn({s.b, s.p, s.m});
      const auto grad_logits = torch::_softmax_backward_data(grad, probs, 2, probs.scalar_type());
      const auto expected = grad_logits * 10.0 * (1 - t * t) / std::sqrt(static_cast<double>(d));
      const bool contracted = model::pointer_softmax_sum_contracted();
      CHECK(torch::equal(model::fused_pointer_score_gradient(t, allowed, grad, 10.0, d, contracted), expected));
      CHECK(torch::equal(model::fused_pointer_score_gradient(t, mask, grad, 10.0, d, contracted), expected));
    }
  }
  // Inputs it does not take: a bias of another shape, a non-contiguous gradient, float64.
  const auto state = torch::randn({2, 50, 128}), keys = torch::randn({2, 128, 51}), mask = torch::zeros({2, 50, 51});
  CHECK_FALSE(model::fused_pointer_saving(state, keys, torch::randn({2, 50, 51}), mask, 10.0, true).probs.defined());
  const auto t = torch::rand({2, 50, 51});
  CHECK_FALSE(model::fused_pointer_score_gradient(t, mask, torch::randn({2, 51, 50}).transpose(1, 2), 10.0, 128, false).defined());
  CHECK_FALSE(model::fused_pointer_score_gradient(t.to(torch::kFloat64), mask, t, 10.0, 128, false).defined());
}

TEST_CASE("the recomputing glimpse has the plain attention's forward and gradients") {
  // Where the one-pass softmax is built it must have passed its probe on this machine (AVX2
  // CPUs with Debian's torch); the forward checks below then hold it to torch's bits.
  INFO("fused softmax in use: " << model::glimpse_uses_fused_softmax());
  if (model::kernels::masked_softmax_supported()) CHECK(model::glimpse_uses_fused_softmax());
  SECTION("forward bitwise, gradients within 1e-5 relative of autograd (float32, decoder shapes)") {
    // d = 16: the scale and the mask enter the product's epilogue.
    const auto in = glimpse_inputs(torch::kFloat32, 3, 8, 20, 21, 16);
    const auto plain = model::multi_head_attention(in.q, in.k, in.v, in.mask);
    const auto recomputed = model::glimpse(in.q, model::prepare_glimpse_keys(in.k, in.v), in.mask);
    CHECK(torch::equal(plain, recomputed));
    const auto w = torch::randn(plain.sizes());
    const auto expected = grads_of(plain, in, w);
    const auto got = grads_of(recomputed, in, w);
    for (std::size_t i = 0; i < 3; ++i) {
      INFO("input " << i << " relative difference " << max_relative(got[i], expected[i]));
      CHECK(max_relative(got[i], expected[i]) < 1e-5);
    }
  }
  SECTION("a boolean mask (what the decoder passes, and keeps for the backward) is its 0 / -inf mask, to the bit") {
    const auto in = glimpse_inputs(torch::kFloat32, 3, 8, 20, 21, 16);
    const auto allowed = in.mask == 0;
    REQUIRE(torch::equal(model::additive_mask(allowed), in.mask));
    const auto keys = model::prepare_glimpse_keys(in.k, in.v);
    const auto from_float = model::glimpse(in.q, keys, in.mask), from_bool = model::glimpse(in.q, keys, allowed);
    CHECK(torch::equal(from_float, from_bool));
    const auto w = torch::randn(from_float.sizes());
    const auto g_float = grads_of(from_float, in, w), g_bool = grads_of(from_bool, in, w);
    for (std::size_t i = 0; i < 3; ++i) CHECK(torch::equal(g_float[i], g_bool[i]));
  }
  SECTION("forward bitwise where 1 / sqrt(d) is not exact (d = 8: the separate division)") {
    const auto in = glimpse_inputs(torch::kFloat32, 2, 4, 9, 10, 8);
    CHECK(torch::equal(model::multi_head_attention(in.q, in.k, in.v, in.mask),
                       model::glimpse(in.q, model::prepare_glimpse_keys(in.k, in.v), in.mask)));
  }
  SECTION("outside autograd too, and the mask is left as it was") {
    torch::NoGradGuard no_grad;
    const auto in = glimpse_inputs(torch::kFloat32, 2, 1, 7, 9, 16);  // one head: the mask could alias the scores
    const auto mask_before = in.mask.clone();
    CHECK(torch::equal(model::multi_head_attention(in.q, in.k, in.v, in.mask),
                       model::glimpse(in.q, model::prepare_glimpse_keys(in.k, in.v), in.mask)));
    CHECK(torch::equal(in.mask, mask_before));
  }
  SECTION("gradients match central finite differences (float64)") {
    const auto in = glimpse_inputs(torch::kFloat64, 1, 2, 3, 4, 2);
    const auto w = torch::randn({1, 3, 4}, torch::kFloat64);
    const auto analytic = grads_of(model::glimpse(in.q, model::prepare_glimpse_keys(in.k, in.v), in.mask), in, w);
    check_finite_differences([&] { return (model::glimpse(in.q, model::prepare_glimpse_keys(in.k, in.v), in.mask) * w).sum(); },
                             {in.q, in.k, in.v}, analytic);
  }
  SECTION("a model's gradients through the recomputing glimpse and pointer match the plain graph's") {
    // A sampled training rollout with the recomputing glimpse, then the same tours teacher-forced
    // through the plain autograd graph: the probabilities are bitwise the same, and so must the
    // gradients be, to round-off (the decoder keys sum every step's glimpse contribution).
    torch::manual_seed(3);
    auto m = model::build_model(small("mtpomo", "fge"));
    auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
    const auto inst = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("CVRP"), 3, gen);
    model::RolloutOptions o;
    o.decode = model::Decode::Sample;
    o.gen = at::make_generator<at::CPUGeneratorImpl>(5);
    m->train();
    const auto params = m->parameters();
    const auto r = model::rollout(*m, inst, o);
    const auto grads = torch::autograd::grad({r.log_prob.sum()}, params, {}, c10::nullopt, false, /*allow_unused=*/true);
    model::RolloutOptions forced;
    forced.forced_actions = r.actions;
    forced.arithmetic = model::DecoderArithmetic::Reference;
    const auto plain = model::rollout(*m, inst, forced);
    const auto plain_grads = torch::autograd::grad({plain.log_prob.sum()}, params, {}, c10::nullopt, false, /*allow_unused=*/true);
    CHECK(torch::equal(plain.chosen_prob.slice(2, 2), r.chosen_prob.slice(2, 2)));
    // Relative error per parameter, ||g - g_plain|| / ||g_plain||; a parameter whose gradient is
    // zero but for round-off (biases ahead of an instance norm) is measured against 1 % of the
    // largest gradient norm of the model instead, since relative to itself it is noise over
    // noise. Measured here: at most 1.4e-5 (float32 sums over 40 steps in another order); the
    // exactness of each backward is shown in float64 by the finite-difference sections.
    double largest = 0;
    for (const auto& g : plain_grads) {
      if (g.defined()) largest = std::max(largest, g.norm().item<double>());
    }
    int compared = 0;
    for (std::size_t i = 0; i < params.size(); ++i) {
      REQUIRE(grads[i].defined() == plain_grads[i].defined());
      if (!grads[i].defined()) continue;  // e.g. the depot embedding of a model that never reads it
      ++compared;
      const double norm = plain_grads[i].norm().item<double>(), diff = (grads[i] - plain_grads[i]).norm().item<double>();
      INFO("parameter " << i << ": |g| " << norm << ", |g - g_plain| " << diff << " (largest |g| " << largest << ")");
      CHECK(diff / std::max(norm, 1e-2 * largest) < 5e-5);
    }
    CHECK(compared > 10);
  }
}

TEST_CASE("the saved-activation budget keeps what fits, refuses the rest, and ends with its scope") {
  CHECK_FALSE(model::SavedActivationBudget::reserve(1));  // no scope: nothing is kept
  {
    const model::SavedActivationBudget budget(100);
    CHECK(model::SavedActivationBudget::reserve(60));
    CHECK_FALSE(model::SavedActivationBudget::reserve(41));  // refused whole, nothing taken
    CHECK(model::SavedActivationBudget::reserve(40));
    CHECK(model::SavedActivationBudget::reserved() == 100);
    CHECK_FALSE(model::SavedActivationBudget::reserve(1));
    {
      const model::SavedActivationBudget inner(10);
      CHECK(model::SavedActivationBudget::reserved() == 0);
      CHECK(model::SavedActivationBudget::reserve(10));
    }
    CHECK(model::SavedActivationBudget::reserved() == 100);  // the outer scope's account again
  }
  {
    const model::SavedActivationBudget budget(100);
    CHECK(model::SavedActivationBudget::reserve(50, 0.5));        // up to half the budget
    CHECK_FALSE(model::SavedActivationBudget::reserve(1, 0.5));   // the half is full
    CHECK(model::SavedActivationBudget::reserve(50));             // the rest is the others'
  }
  CHECK_FALSE(model::SavedActivationBudget::reserve(1));
  CHECK(model::SavedActivationBudget::reserved() == 0);
}

TEST_CASE("kept and recomputed decoder activations give the same probabilities and gradients, to the bit") {
  // One sampled training rollout and its gradients three times: everything recomputed (no
  // budget), everything kept, and a budget that runs out part-way through the rollout.
  for (const std::string strategy : {"pre", "carm"}) {
    DYNAMIC_SECTION(strategy) {
      torch::manual_seed(3);
      auto m = model::build_model(small("mtpomo", strategy));
      auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
      const auto inst = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("VRPTW"), 3, gen);
      m->train();
      const auto params = m->parameters();
      struct Run {
        at::Tensor probs;
        std::vector<at::Tensor> grads;
        int64_t kept_bytes;
      };
      auto run = [&](std::optional<int64_t> budget) {
        std::optional<model::SavedActivationBudget> scope;
        if (budget) scope.emplace(*budget);
        model::RolloutOptions o;
        o.decode = model::Decode::Sample;
        o.gen = at::make_generator<at::CPUGeneratorImpl>(5);
        const auto r = model::rollout(*m, inst, o);
        const int64_t kept = model::SavedActivationBudget::reserved();
        return Run{r.chosen_prob, torch::autograd::grad({r.log_prob.sum()}, params, {}, c10::nullopt, false, true), kept};
      };
      const auto recomputed = run(std::nullopt);
      const auto kept = run(int64_t{1} << 30);
      CHECK(recomputed.kept_bytes == 0);
      CHECK(kept.kept_bytes > 0);
      const auto partly = run(kept.kept_bytes / 3);
      CHECK(partly.kept_bytes > 0);
      CHECK(partly.kept_bytes < kept.kept_bytes);
      for (const auto* other : {&kept, &partly}) {
        CHECK(torch::equal(other->probs, recomputed.probs));
        for (std::size_t i = 0; i < params.size(); ++i) {
          REQUIRE(other->grads[i].defined() == recomputed.grads[i].defined());
          if (other->grads[i].defined()) CHECK(torch::equal(other->grads[i], recomputed.grads[i]));
        }
      }
    }
  }
}

TEST_CASE("the recomputing pointer has the plain expression's forward and gradients") {
  auto inputs = [](torch::Dtype dtype, int64_t b, int64_t p, int64_t m, int64_t d) {
    const auto in = pointer_inputs(17, dtype, b, p, m, d);
    return std::make_tuple(in.state, in.keys, in.mask);
  };
  auto plain = [](const at::Tensor& s, const at::Tensor& k, const at::Tensor& mask) {
    return torch::softmax(10.0 * torch::tanh(torch::matmul(s, k) / std::sqrt(static_cast<double>(s.size(2)))) + mask, 2);
  };
  SECTION("forward bitwise, gradients within 1e-5 relative (float32, decoder shapes)") {
    const auto [state, keys, mask] = inputs(torch::kFloat32, 4, 20, 21, 128);
    const auto expected = plain(state, keys, mask);
    const auto got = model::pointer_probs(state, keys, mask, 10.0);
    CHECK(torch::equal(expected, got));
    const auto w = torch::randn(expected.sizes());
    const auto ge = torch::autograd::grad({(expected * w).sum()}, {state, keys});
    const auto gg = torch::autograd::grad({(got * w).sum()}, {state, keys});
    for (std::size_t i = 0; i < 2; ++i) CHECK(max_relative(gg[i], ge[i]) < 1e-5);
  }
  SECTION("a boolean mask gives the float mask's probabilities and gradients, to the bit") {
    const auto [state, keys, mask] = inputs(torch::kFloat32, 4, 20, 21, 128);
    const auto allowed = mask == 0;
    const auto from_float = model::pointer_probs(state, keys, mask, 10.0);
    const auto from_bool = model::pointer_probs(state, keys, allowed, 10.0);
    CHECK(torch::equal(from_float, from_bool));
    const auto w = torch::randn(from_float.sizes());
    const auto gf = torch::autograd::grad({(from_float * w).sum()}, {state, keys});
    const auto gb = torch::autograd::grad({(from_bool * w).sum()}, {state, keys});
    for (std::size_t i = 0; i < 2; ++i) CHECK(torch::equal(gf[i], gb[i]));
  }
  SECTION("gradients match central finite differences (float64)") {
    const auto [state, keys, mask] = inputs(torch::kFloat64, 1, 3, 4, 2);
    const auto w = torch::randn({1, 3, 4}, torch::kFloat64);
    const auto analytic = torch::autograd::grad({(model::pointer_probs(state, keys, mask, 10.0) * w).sum()}, {state, keys});
    check_finite_differences([&] { return (model::pointer_probs(state, keys, mask, 10.0) * w).sum(); }, {state, keys},
                             analytic);
  }
}

namespace {

/// Five generated VRPTW20 instances as an evaluation dataset.
train::LoadedDataset generated_vrptw20(uint64_t seed) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  train::LoadedDataset data;
  data.spec.name = "generated";
  data.instances = generate({Protocol::Mvmoe, 20, 0}, Variant::parse("VRPTW"), 5, gen);
  return data;
}

}  // namespace

TEST_CASE("evaluation gives the same scores on any number of workers") {
  torch::manual_seed(2);
  auto m = model::build_model(small("mtpomo", "carm"));
  train::LoadedDataset data = generated_vrptw20(4);
  auto scores = [&](int threads, int64_t batch) {
    train::EvalConfig e;
    e.threads = threads;
    e.batch_size = batch;
    std::vector<double> out;
    for (const auto& s : train::evaluate(*m, data, e).scores) {
      out.push_back(s.obj);
      out.push_back(s.obj_noaug);
    }
    return out;
  };
  const auto one = scores(1, 0);
  CHECK(scores(2, 0) == one);
  CHECK(scores(3, 2) == one);
  SECTION("one instance over several workers: its augmentations are cut into groups") {
    data.instances = data.instances.slice(0, 1);
    const auto single = scores(1, 0);
    CHECK(scores(2, 0) == single);
    CHECK(scores(8, 0) == single);
  }
}

TEST_CASE("MVMoE-L's greedy evaluation gives the same scores on any number of workers, chunk after chunk") {
  // Its chunks decode in order from one generator (each draws one branch per decoder call for the
  // whole chunk); each chunk's rows are split over the workers, which share the gate and the draws.
  torch::manual_seed(3);
  auto m = model::build_model(small("mvmoe_light", "carm"));
  const train::LoadedDataset data = generated_vrptw20(5);
  auto run = [&](int threads, int64_t batch, int64_t aug) {
    train::EvalConfig e;
    e.threads = threads;
    e.batch_size = batch;
    e.aug = aug;
    e.seed = 11;
    return train::evaluate(*m, data, e);
  };
  for (const int64_t aug : {int64_t{1}, int64_t{8}}) {
    INFO("aug " << aug);
    const auto one = run(1, 2, aug);  // three chunks: 2, 2 and 1 instances
    CHECK(one.workers == 1);
    // The last chunk's gate and branches, as the first worker's decoder holds them.
    const auto gate = m->light_decoder().light_gate().clone();
    const auto branches = m->light_decoder().light_branches();
    for (const int threads : {2, 3}) {
      INFO(threads << " workers");
      const auto many = run(threads, 2, aug);
      CHECK(many.workers == threads);
      CHECK(torch::equal(m->light_decoder().light_gate(), gate));
      // The first worker's shard may finish a few calls early: its draws are a prefix of the chunk's.
      const auto& drawn = m->light_decoder().light_branches();
      REQUIRE(drawn.size() <= branches.size());
      CHECK(std::equal(drawn.begin(), drawn.end(), branches.begin()));
      CHECK(!drawn.empty());
      CHECK(many.decode_steps == one.decode_steps);
      REQUIRE(many.scores.size() == one.scores.size());
      for (std::size_t i = 0; i < one.scores.size(); ++i) {
        CHECK(many.scores[i].obj == one.scores[i].obj);
        CHECK(many.scores[i].obj_noaug == one.scores[i].obj_noaug);
      }
    }
  }
  // The draws matter: another seed for the branches changes some score (or the test says nothing).
  train::EvalConfig reseeded;
  reseeded.threads = 2;
  reseeded.batch_size = 2;
  reseeded.seed = 12;
  const auto other = train::evaluate(*m, data, reseeded);
  const auto base = run(2, 2, 8);
  int64_t differ = 0;
  for (std::size_t i = 0; i < base.scores.size(); ++i) differ += other.scores[i].obj != base.scores[i].obj;
  CHECK(differ > 0);
}

TEST_CASE("a sharded training step gives the same weights on any number of workers") {
  // MVMoE's shards also sum their MoE balance terms, decoding in lockstep; MVMoE-L's share its gate.
  for (const std::string backbone : {"mtpomo", "mvmoe", "mvmoe_light"}) {
    DYNAMIC_SECTION(backbone) {
      TempDir dir;
      auto digest = [&](const std::string& name, const std::vector<std::string>& extra) {
        std::vector<std::string> o{"run.dir=" + dir.file(name), "env.size=20", "model.backbone=" + backbone, "model.strategy=carm",
                                   "model.embedding_dim=16", "model.heads=2", "model.encoder_layers=1", "model.ff_hidden=32",
                                   "train.epochs=1", "train.instances_per_epoch=12", "train.batch_size=6",
                                   "train.validate_every=0", "train.log_every=1"};
        o.insert(o.end(), extra.begin(), extra.end());
        const auto run = train::RunDirectory::create(dir.file(name));
        return train::train(Config::load(run_config_schema(), {}, o), run, false).digest;
      };
      const auto three_shards = digest("a", {"train.shards=3", "train.threads=1"});
      CHECK(digest("b", {"train.shards=3", "train.threads=2"}) == three_shards);
      // Keeping the decoder's activations or recomputing them changes no bit either.
      CHECK(digest("e", {"train.shards=3", "train.threads=2", "train.saved_activations_mib=0"}) == three_shards);
      CHECK(digest("c", {"train.shards=3", "train.threads=3"}) == three_shards);
      // The shards are part of the numbers: another split is another (equally valid) stream.
      CHECK(digest("d", {"train.shards=1"}) != three_shards);
    }
  }
}

TEST_CASE("train.shards: automatic where the batch splits, refused under batch norm") {
  train::TrainConfig t;
  t.batch_size = 64;
  CHECK(train::training_shards(t, small("mtpomo")) == 2);
  CHECK(train::training_shards(t, small("routefinder")) == 2);
  CHECK(train::training_shards(t, small("mvmoe")) == 2);  // its shards sum their MoE balance terms
  CHECK(train::training_shards(t, small("mvmoe_light")) == 2);  // and share the batch-level gate
  auto batch_norm = small("mtpomo");
  batch_norm.norm = "batch";
  CHECK(train::training_shards(t, batch_norm) == 1);
  t.shards = 4;
  CHECK(train::training_shards(t, small("reld")) == 4);
  CHECK(train::training_shards(t, small("mvmoe")) == 4);
  CHECK(train::training_shards(t, small("mvmoe_light")) == 4);
  CHECK_THROWS_WITH(train::training_shards(t, batch_norm), Catch::Contains("batch norm couples the instances of a batch"));
  t.shards = 65;
  CHECK_THROWS_WITH(train::training_shards(t, small("mtpomo")), Catch::Contains("more than train.batch_size"));
}

TEST_CASE("a replica copies weights and mode, and leaves the default generator where it was") {
  torch::manual_seed(9);
  auto m = model::build_model(small("reld", "carm"));
  m->eval();
  const auto before = torch::rand({4});
  torch::manual_seed(9);
  (void)model::build_model(small("reld", "carm"));
  auto replica = model::replicate(*m);
  CHECK(torch::equal(torch::rand({4}), before));
  CHECK_FALSE(replica->is_training());
  const auto a = m->parameters(), b = replica->parameters();
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(torch::equal(a[i], b[i]));
    CHECK(a[i].data_ptr() != b[i].data_ptr());
  }
}

TEST_CASE("run_tasks runs every task once and rethrows the lowest failing task's error") {
  std::vector<std::atomic<int>> runs(50);
  train::run_tasks(50, 3, [&](int64_t i, int) { ++runs[static_cast<std::size_t>(i)]; });
  for (const auto& r : runs) CHECK(r.load() == 1);
  CHECK_THROWS_WITH(train::run_tasks(10, 4,
                                     [](int64_t i, int) {
                                       if (i == 3 || i == 7) throw std::runtime_error("task " + std::to_string(i));
                                     }),
                    "task 3");
}

TEST_CASE("the FLOP counter counts 2 m k n per product, forward and backward") {
  const auto a = torch::rand({8, 5}, torch::requires_grad()), b = torch::rand({5, 3});
  const auto x = torch::rand({4, 6, 2}), y = torch::rand({4, 2, 7});
  train::FlopCounter counter;
  (void)torch::mm(a, b);
  CHECK(counter.flops() == 2.0 * 8 * 5 * 3);
  (void)torch::bmm(x, y);
  CHECK(counter.flops() == 2.0 * 8 * 5 * 3 + 2.0 * 4 * 6 * 2 * 7);
  const double before_backward = counter.flops();
  torch::mm(a, b).sum().backward();  // forward 2*8*5*3, backward grad_a = g (8x3) @ b^T (3x5)
  CHECK(counter.flops() - before_backward == 2.0 * 8 * 5 * 3 + 2.0 * 8 * 3 * 5);
  const double before_in_place = counter.flops();
  auto c = torch::zeros({4, 6, 7});
  c.baddbmm_(x, y);  // an operator of its own
  CHECK(counter.flops() - before_in_place == 2.0 * 4 * 6 * 2 * 7);
  const double before_direct = counter.flops();
  const auto p = torch::rand({3, 20, 16}), q = torch::rand({3, 16, 21});
  (void)model::batched_matmul(p, q);  // BLAS called directly, counted all the same
  CHECK(counter.flops() - before_direct == 2.0 * 3 * 20 * 16 * 21);
  // The decoder's own kernels: the blocked glimpse's two products, the fused pointer's one.
  const double before_decoder = counter.flops();
  const auto heads_q = torch::rand({2, 8, 30, 16}), k = torch::rand({2, 8, 31, 16}), v = torch::rand({2, 8, 31, 16});
  const auto keys = model::prepare_glimpse_keys(k, v);
  REQUIRE(model::blocked_glimpse(heads_q, keys.keys_t, keys.values, torch::zeros({2, 30, 31})).defined());
  CHECK(counter.flops() - before_decoder == 2 * (2.0 * 2 * 8 * 30 * 16 * 31));
  const double before_pointer = counter.flops();
  REQUIRE(model::fused_pointer(torch::rand({2, 30, 128}), torch::rand({2, 128, 31}), torch::zeros({2, 30, 31}), 10.0).defined());
  CHECK(counter.flops() - before_pointer == 2.0 * 2 * 30 * 128 * 31);
  if (model::fused_backward_available()) {  // the fused glimpse backward (AVX-512): four products of q k^T's size
    const double before_backward_kernel = counter.flops();
    const auto weights = torch::softmax(torch::rand({2, 8, 30, 31}), 3);
    REQUIRE(model::fast_glimpse_backward(heads_q, keys.keys_t, keys.values, weights, torch::rand({2, 30, 128})).size() == 3);
    CHECK(counter.flops() - before_backward_kernel == 4 * (2.0 * 2 * 8 * 30 * 16 * 31));
  }
  CHECK_THROWS_AS(train::FlopCounter(), Error);
}
