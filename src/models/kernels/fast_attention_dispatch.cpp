#include "models/kernels/fast_attention.h"

namespace nco::model::kernels {

const FastAttentionKernels* fast_attention_kernels(Isa isa) {
  // An instruction set the CPU lacks runs nothing (cpu_isa() is the widest it has).
  if (static_cast<int>(isa) > static_cast<int>(cpu_isa())) return nullptr;
  switch (isa) {
    case Isa::Avx512: return avx512_fast_attention();
    case Isa::Avx2: return avx2_fast_attention();
    case Isa::Portable: return nullptr;
  }
  return nullptr;
}

const FastAttentionKernels* active_fast_attention() {
  static const FastAttentionKernels* const active = fast_attention_kernels(active_isa());
  return active;
}

}  // namespace nco::model::kernels
