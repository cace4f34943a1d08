// nco's own decoder arithmetic (eval.fast_attention, models/fast_decoder.h) against the official
// path: the same function to float round-off at every width the vector code splits differently
// (partial registers, partial tiles, partial row blocks), masked nodes at exactly zero, the decoder
// wiring (only where asked; under autograd the glimpse alone), and the step-level outputs of a real model.
// Each test runs the active instruction set's kernels (NCO_ISA) and, at the kernel level, every
// instruction set this CPU has (AVX2 and AVX-512 on an AVX-512 machine); SKIPPED where the CPU
// has neither.
#include <catch2/catch.hpp>

#include <torch/types.h>
#include <torch/utils.h>

#include <cmath>

#include "envs/generator.h"
#include "models/blocks.h"
#include "models/decoder.h"
#include "models/fast_decoder.h"
#include "models/glimpse.h"
#include "models/model.h"
#include "models/policy.h"
#include "support/models.h"
#include "support/skip.h"

using namespace nco;
using namespace nco::model;
using namespace nco::test;

namespace {

// Masks with about 40 % of the nodes hidden at random, never the depot; one row leaves only the
// depot and one only the last node (a weight of exactly 1).
at::Tensor random_allowed(int64_t b, int64_t p, int64_t m) {
  auto allowed = torch::rand({b, p, m}) > 0.4;
  allowed.select(2, 0).fill_(true);
  if (p > 1) {
    allowed[0][1].fill_(false);
    allowed[0][1][0] = true;
  }
  if (p > 2 && m > 1) {
    allowed[0][2].fill_(false);
    allowed[0][2][m - 1] = true;
  }
  return allowed;
}

double max_abs(const at::Tensor& t) { return t.abs().max().item<double>(); }

// Every instruction set whose kernels this build has and this CPU runs, whatever NCO_ISA asks:
// on an AVX-512 machine both the AVX-512 and the AVX2 kernels are held to the official path.
std::vector<std::pair<const char*, const kernels::FastAttentionKernels*>> runnable_kernels() {
  std::vector<std::pair<const char*, const kernels::FastAttentionKernels*>> out;
  for (const auto isa : {kernels::Isa::Avx2, kernels::Isa::Avx512}) {
    if (const auto* k = kernels::fast_attention_kernels(isa)) out.emplace_back(kernels::isa_name(isa), k);
  }
  return out;
}

}  // namespace

TEST_CASE("the fast glimpse is the official glimpse to float round-off at every width", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::NoGradGuard no_grad;
  torch::manual_seed(11);
  // Widths around the 16-lane register and the 48-node tile; rows around the 8-row block.
  for (const int64_t m : {1, 5, 16, 17, 33, 48, 49, 101, 1001}) {
    for (const int64_t p : {1, 3, 8, 9, 37}) {
      DYNAMIC_SECTION("M = " << m << ", P = " << p) {
        const int64_t b = 2, h = 8, d = 16;
        // q as reshape_by_heads leaves it: (B, H, P, d) over a (B, P, H*d) tensor.
        const auto q = (torch::randn({b, p, h, d}) * 2).transpose(1, 2);
        const GlimpseKeys keys = prepare_glimpse_keys(torch::randn({b, h, m, d}) * 2, torch::randn({b, h, m, d}));
        const auto allowed = random_allowed(b, p, m);
        const auto official = glimpse(q, keys, allowed);
        const auto fast = glimpse(q, keys, NodeMask::of(allowed), DecoderArithmetic::Fast);
        REQUIRE(fast.sizes() == official.sizes());
        const double err = max_abs(fast - official);
        INFO("max |fast - official| = " << err << " of max |out| " << max_abs(official));
        CHECK(err <= 2e-6 * std::max(1.0, max_abs(official)));
        // A row that may attend one node only returns that node's values exactly.
        if (p > 1) CHECK(torch::equal(fast[0][1], official[0][1]));
        CHECK(torch::equal(fast, fast_glimpse(q, keys.keys_t, keys.values, additive_mask(allowed))));
        for (const auto& [isa, k] : runnable_kernels()) {
          const auto each = fast_glimpse(q, keys.keys_t, keys.values, additive_mask(allowed), k);
          INFO(isa << ": max |fast - official| = " << max_abs(each - official));
          CHECK(max_abs(each - official) <= 2e-6 * std::max(1.0, max_abs(official)));
          if (p > 1) CHECK(torch::equal(each[0][1], official[0][1]));
        }
      }
    }
  }
}

TEST_CASE("the fast glimpse takes a float bias mask (CaDA's) and rejects what it does not cover", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::NoGradGuard no_grad;
  torch::manual_seed(12);
  const int64_t b = 1, h = 8, d = 16, p = 10, m = 51;
  const auto q = torch::randn({b, p, h, d}).transpose(1, 2);
  const GlimpseKeys keys = prepare_glimpse_keys(torch::randn({b, h, m, d}), torch::randn({b, h, m, d}));
  const auto bias = (torch::rand({b, p, m}) > 0.5).to(torch::kFloat32);
  const auto official = glimpse(q, keys, bias);
  CHECK(max_abs(glimpse(q, keys, NodeMask::of(bias), DecoderArithmetic::Fast) - official) <= 2e-6 * max_abs(official));
  // Heads of another width, or doubles: not the kernel's (the caller takes the official path).
  const auto q8 = torch::randn({b, p, 16, 8}).transpose(1, 2);
  const GlimpseKeys keys8 = prepare_glimpse_keys(torch::randn({b, 16, m, 8}), torch::randn({b, 16, m, 8}));
  CHECK_FALSE(fast_glimpse(q8, keys8.keys_t, keys8.values, bias).defined());
  CHECK(torch::equal(glimpse(q8, keys8, NodeMask::of(bias), DecoderArithmetic::Fast), glimpse(q8, keys8, bias)));
  CHECK_FALSE(fast_glimpse(q.to(torch::kDouble), keys.keys_t.to(torch::kDouble), keys.values.to(torch::kDouble),
                           bias.to(torch::kDouble))
                  .defined());
}

TEST_CASE("the fast pointer is the official pointer to float round-off, masked nodes at exactly zero", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::NoGradGuard no_grad;
  torch::manual_seed(13);
  for (const int64_t m : {1, 5, 16, 17, 48, 51, 101, 1001}) {
    for (const int64_t p : {1, 7, 9, 20}) {
      for (const bool transposed : {true, false}) {
        for (const bool biased : {false, true}) {
          DYNAMIC_SECTION("M = " << m << ", P = " << p << (transposed ? ", encoder keys" : ", folded keys")
                                 << (biased ? ", node bias" : "")) {
            const int64_t b = 2, d = 128;
            // Scores from about -3 to 3 sqrt(d): tanh from linear to saturated.
            const auto state = torch::randn({b, p, d});
            const auto keys = transposed ? (torch::randn({b, m, d}) * 1.5).transpose(1, 2) : torch::randn({b, d, m}) * 1.5;
            const auto bias = biased ? torch::randn({b, 1, m}) * 3 : at::Tensor();
            const auto allowed = random_allowed(b, p, m);
            const NodeMask mask = NodeMask::of(allowed);
            const auto official = pointer_probs(state, keys, mask, 10.0, bias);
            const auto fast = pointer_probs(state, keys, mask, 10.0, bias, DecoderArithmetic::Fast);
            REQUIRE(fast.sizes() == official.sizes());
            const double err = max_abs(fast - official);
            INFO("max |fast - official| = " << err);
            CHECK(err <= 2e-6);
            CHECK(torch::equal(fast.masked_select(~allowed), torch::zeros({(~allowed).sum().item<int64_t>()})));
            CHECK(max_abs(fast.sum(2) - 1) <= 2e-6);
            if (p > 1) CHECK(fast[0][1][0].item<float>() == 1.0f);
            for (const auto& [isa, k] : runnable_kernels()) {
              const auto each = fast_pointer(state, keys, bias, mask.additive, 10.0, k);
              REQUIRE(each.defined());
              INFO(isa << ": max |fast - official| = " << max_abs(each - official));
              CHECK(max_abs(each - official) <= 2e-6);
              CHECK(torch::equal(each.masked_select(~allowed), torch::zeros({(~allowed).sum().item<int64_t>()})));
            }
          }
        }
      }
    }
  }
}

TEST_CASE("fast attention runs only where asked, and under autograd keeps the glimpse's gradient", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  torch::manual_seed(14);
  const int64_t b = 1, h = 8, d = 16, p = 6, m = 21;
  const auto q = torch::randn({b, p, h, d}).transpose(1, 2).requires_grad_(true);
  const GlimpseKeys keys = prepare_glimpse_keys(torch::randn({b, h, m, d}), torch::randn({b, h, m, d}));
  const auto allowed = random_allowed(b, p, m);
  // Under autograd (train.fast_attention): the same fused forward, recorded for the fused
  // backward (test_fast_training.cpp); the official arithmetic stays the official path.
  const auto tracked = glimpse(q, keys, NodeMask::of(allowed), DecoderArithmetic::Fast);
  CHECK(tracked.requires_grad());
  const auto tracked_official = glimpse(q, keys, allowed);
  CHECK(tracked_official.requires_grad());
  torch::NoGradGuard no_grad;
  const auto official = glimpse(q, keys, allowed);
  const auto fast = glimpse(q, keys, NodeMask::of(allowed), DecoderArithmetic::Fast);
  CHECK(torch::equal(tracked, fast));
  CHECK(torch::equal(tracked_official, official));
  // Not the same bits (else this test could not tell the paths apart), the same function.
  CHECK_FALSE(torch::equal(fast, official));
  CHECK(max_abs(fast - official) <= 2e-6 * max_abs(official));
}

TEST_CASE("a model decodes the same tours in fast attention, with step probabilities to round-off", "[models][fast]") {
  if (!fast_attention_available()) NCO_SKIP(Missing::Tool, "no fast kernels at this instruction set (AVX2 or AVX-512 needed)");
  struct Case {
    const char* backbone;
    const char* strategy;
    Protocol protocol;
  };
  // Every backbone's decoder: the glimpse (CaDA's with its bias mask) and the pointer, over the
  // encoder's keys or, factored, the folded ones (with their node bias); CARM's modulated query.
  const Case cases[] = {{"mtpomo", "pre", Protocol::Mvmoe},        {"mtpomo", "carm", Protocol::Mvmoe},
                        {"mvmoe", "pre", Protocol::Mvmoe},         {"reld", "pre", Protocol::Mvmoe},
                        {"routefinder", "pre", Protocol::RouteFinder}, {"cada", "pre", Protocol::RouteFinder}};
  torch::InferenceMode inference;
  for (const Case& c : cases) {
    for (const bool factored : {false, true}) {
      DYNAMIC_SECTION(c.backbone << " " << c.strategy << (factored ? " factored" : "")) {
        // Heads of 16, the kernels' width; otherwise small.
        model::ModelConfig config = small(c.backbone, c.strategy);
        config.protocol = c.protocol;
        if (c.protocol == Protocol::RouteFinder) config.task.reset();
        config.embedding = 64;
        config.heads = 4;
        config.ff_hidden = 128;
        torch::manual_seed(3);
        auto m = model::build_model(config);
        m->eval();
        auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
        const Instance inst = generate({c.protocol, 50, 0}, Variant::parse("CVRPTW"), 4, gen);
        RolloutOptions official_options;
        official_options.factored = factored;
        official_options.track_near_ties = true;
        RolloutOptions fast_options = official_options;
        fast_options.arithmetic = DecoderArithmetic::Fast;
        const Rollout official = rollout(*m, inst, official_options);
        const Rollout fast = rollout(*m, inst, fast_options);
        CHECK(m->light_decoder().arithmetic() == DecoderArithmetic::Fast);
        REQUIRE(fast.actions.size(2) == official.actions.size(2));
        // The same tours wherever the official decode had no near-tie that round-off could flip,
        // and there the same probability of every step to round-off.
        const auto same = (fast.actions == official.actions).all(2);
        const auto clear = official.min_top2_gap >= 1e-5;
        INFO(same.sum().item<int64_t>() << " of " << same.numel() << " tours the same");
        CHECK((same | ~clear).all().item<bool>());
        REQUIRE(same.any().item<bool>());
        const auto both = same.unsqueeze(2).expand_as(fast.chosen_prob);
        CHECK(max_abs((fast.chosen_prob - official.chosen_prob).masked_select(both)) <= 1e-5);
      }
    }
  }
}
