// Helpers for the model tests.
#pragma once

#include <cstdlib>

#include <torch/types.h>

#include <string>
#include <vector>

#include "problem/dataset.h"
#include "models/fast_decoder.h"
#include "models/glimpse.h"
#include "models/model.h"
#include "support/temp_dir.h"

namespace nco::test {

/// A model of `backbone` with `strategy` at the paper's full size (d 128, 6 layers, 8 heads, FFN 512).
inline model::ModelConfig full_size(const std::string& backbone, const std::string& strategy = "pre") {
  model::ModelConfig c;
  c.backbone = backbone;
  c.strategy = model::QueryStrategy::preset(strategy);
  if (model::backbone_info(backbone).single_task) c.task = Variant::parse("OVRPLTW");
  return c;
}

/// A small model for fast tests.
inline model::ModelConfig small(const std::string& backbone, const std::string& strategy = "pre") {
  model::ModelConfig c = full_size(backbone, strategy);
  c.embedding = 32;
  c.heads = 4;
  c.encoder_layers = 2;
  c.ff_hidden = 64;
  return c;
}

/// `num` instances from `offset` of a bundled N=50 MVMoE test file (its first 20 instances).
inline Instance bundled(const std::string& variant, int64_t num = 4, int64_t offset = 0) {
  std::string low = variant;
  for (auto& ch : low) ch = static_cast<char>(std::tolower(ch));
  LoadOptions o;
  o.num = num;
  o.offset = offset;
  return Instance::from_set(load_instances(data_file("mvmoe/" + variant + "/" + low + "50_uniform.pkl"), o));
}

/// A way of decoding that the golden comparisons must hold for: the official operations, factored
/// decoding (DecoderImpl::set_factored), nco's fast attention (DecoderArithmetic::Fast), both.
struct DecodingMode {
  bool factored = false;
  model::DecoderArithmetic arithmetic = model::DecoderArithmetic::Official;
  std::string label() const {
    return std::string(factored ? " factored" : "") + (arithmetic == model::DecoderArithmetic::Fast ? " fast" : "");
  }
};

/// Every mode this machine runs: the fast ones only where the CPU has the kernels (AVX2 or
/// AVX-512 at the active instruction set; test_fast_attention reports SKIPPED elsewhere). With
/// NCO_TEST_FAST_MODES_ONLY set (the ctest run at NCO_ISA=avx2, whose official modes the plain run
/// already covers), the fast modes alone where they run.
inline std::vector<DecodingMode> decoding_modes() {
  std::vector<DecodingMode> modes;
  const bool fast = model::fast_attention_available();
  if (!(fast && std::getenv("NCO_TEST_FAST_MODES_ONLY"))) {
    modes = {{false, model::DecoderArithmetic::Official}, {true, model::DecoderArithmetic::Official}};
  }
  if (fast) {
    modes.push_back({false, model::DecoderArithmetic::Fast});
    modes.push_back({true, model::DecoderArithmetic::Fast});
  }
  return modes;
}

}  // namespace nco::test
