// The POMO-family attention model (MTPOMO, MVMoE, MVMoE-L, ReLD, single-task POMO): the encoder
// of encoder.h and the decoder of decoder.h over the MVMoE-protocol features. The backbone files
// configure it; this class only wires features, context and masks.
#pragma once

#include <vector>

#include "models/decoder.h"
#include "models/encoder.h"
#include "models/model.h"

namespace nco::model {

struct AttentionModelOptions {
  EncoderOptions encoder;
  DecoderOptions decoder;
  /// Customer features: [x, y, demand, tw_start, tw_end], or without the windows (single-task
  /// POMO on variants without TW).
  bool tw_features = true;
  /// Columns of C_t = [load, time, length, open] the decoder reads (empty: all four).
  std::vector<int64_t> context_columns;
};

class AttentionModelImpl : public RoutingModelImpl {
 public:
  explicit AttentionModelImpl(const AttentionModelOptions& o);

  void begin(const Instance& instance, c10::optional<at::Generator> gen) override;
  at::Tensor next_probs(const Env& env) override;
  at::Tensor aux_loss() const override;
  DecoderImpl& light_decoder() override { return *decoder_; }
  const at::Tensor& node_embeddings() const override { return encoded_; }

  Decoder& decoder() { return decoder_; }
  /// The encoder output of the current batch (B, N+1, d).
  const at::Tensor& encoded() const { return encoded_; }

 private:
  AttentionModelOptions options_;
  Encoder encoder_{nullptr};
  Decoder decoder_{nullptr};
  at::Tensor encoded_, aux_, context_index_;
};

}  // namespace nco::model
