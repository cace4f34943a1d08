// A sampled decoding step's draw: torch.multinomial(probs, 1) on the rows of a probability
// matrix, the same index from the same generator state and the generator left in the same state,
// in one pass per row.
//
// LibTorch's multinomial draws one sample per row as argmax(p / q) with q ~ Exp(1) (the Gumbel-max
// trick, exponentiated): it fills a whole (rows x M) tensor with exponentials (two 32-bit Mersenne
// twister outputs and a double logarithm each), divides, takes the argmax, and before that checks
// the input in three reductions. In a training step that is a tenth of the time. The official
// code samples with it, and the golden training replays depend on its draws, so this sampler
// keeps them exactly: it advances the generator's engine by the same outputs in the same order,
// computes every exponential that can matter with the same double arithmetic and compares the same
// float quotients, and skips only what cannot change the result. A draw whose probability is 0
// needs no logarithm: its quotient 0 / q is +0 for every q > 0 (q = -0, a draw of exactly 0, is
// still computed, as its quotient is a NaN that argmax would pick).
//
// Most of a row's logarithms are not needed either: only the largest quotients can win, so each
// is first computed with a cheap approximation of known relative error, and only those within
// that error of the row's largest are computed exactly, the way torch computes them.
//
// row_sampler_matches_torch() checks that equality on a probe at first use (different LibTorch
// builds, e.g. with MKL's vectorised exponential, draw otherwise); where it fails, sample_rows
// is torch's multinomial.
#pragma once

#include <ATen/core/Generator.h>
#include <ATen/core/Tensor.h>
#include <c10/util/Optional.h>

#include <cstdint>

#include "models/kernels/sampler_scan.h"

namespace nco::model {

struct RowDraw {
  at::Tensor index;          ///< (rows, 1) int64, as torch::multinomial(probs, 1, false, gen)
  bool drew_zero = false;    ///< some row drew an index whose probability is exactly 0
};

/// probs (rows, M) float, non-negative, each row with a positive sum. Anything else (and any
/// LibTorch whose draws the probe found different) goes to torch::multinomial, which raises its
/// own error on invalid rows; the generator is then advanced only by torch.
RowDraw sample_rows(const at::Tensor& probs, c10::optional<at::Generator> gen);

/// Whether sample_rows gives torch::multinomial's draws and generator state in this process
/// (checked once, on generators of its own).
bool row_sampler_matches_torch();

namespace detail {
/// sample_rows with a given first pass (one instruction set's kernels::ScanRow), without the
/// probe: for the tests that run every instruction set against torch.
RowDraw sample_rows_with(const at::Tensor& probs, c10::optional<at::Generator> gen, kernels::ScanRow scan);
}  // namespace detail

}  // namespace nco::model
