// The choice of scan by active_isa(), and the approximation's formula at the build's baseline
// instruction set (for its test). Without AVX2 there is no scan: compiled for SSE2 alone it is
// slower than torch's own draw, so the sampler hands such CPUs (and NCO_ISA=portable) to torch.
#include "models/kernels/sampler_scan.h"

#include "models/kernels/sampler_scan_impl.h"

namespace nco::model::kernels {

double approximate_exponential(uint64_t bits) { return approx_exponential(bits); }

ScanRow sampler_scan(Isa isa) {
  if (static_cast<int>(isa) > static_cast<int>(cpu_isa())) return nullptr;
  switch (isa) {
    case Isa::Avx512: return avx512_sampler_scan();
    case Isa::Avx2: return avx2_sampler_scan();
    case Isa::Portable: return nullptr;
  }
  return nullptr;
}

ScanRow sampler_scan() {
  static const ScanRow active = [] {
    for (int isa = static_cast<int>(active_isa()); isa > 0; --isa) {
      if (const ScanRow scan = sampler_scan(static_cast<Isa>(isa))) return scan;
    }
    return static_cast<ScanRow>(nullptr);
  }();
  return active;
}

}  // namespace nco::model::kernels
