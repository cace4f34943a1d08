// SGBS+EAS (Choo et al., NeurIPS 2022): EAS-Lay and simulation-guided beam search in turns. Each
// loop makes one EAS iteration, then a beam search with the decoder EAS has adapted so far, its
// beam started at the starts whose sampled tours that iteration found best. The two share one
// incumbent per row: the beam search's tours become what the next EAS iteration imitates.
#pragma once

#include "search/eas.h"
#include "search/sgbs.h"

namespace nco::search {

struct SgbsEasOptions {
  EasOptions eas;   ///< eas.iterations counts loops; eas.parameters must be Layer
  SgbsOptions sgbs;
};

/// The published settings of SGBS+EAS where they differ from EAS's own: lambda 0.01 and no
/// weight decay (the SGBS code's); the loop count is the caller's.
SgbsEasOptions published_sgbs_eas_options();

SearchOutcome sgbs_eas(model::RoutingModelImpl& model, const Instance& instance, const SgbsEasOptions& options,
                       const model::RolloutOptions& rollout);

}  // namespace nco::search
