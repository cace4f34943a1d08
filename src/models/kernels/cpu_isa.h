// Which vector instruction set the decoder's own kernels may use: what this CPU has, capped by the
// NCO_ISA environment variable, so that every kernel path can be run (and tested) on a machine
// that has the widest one.
//
//   NCO_ISA=auto      (or unset) the best this CPU runs
//   NCO_ISA=avx512    AVX-512 F+DQ kernels (fast attention); refused where the CPU lacks them
//   NCO_ISA=avx2      AVX2 + FMA kernels only (fast attention's AVX2 build; the one-pass masked
//                     softmax at torch's bits)
//   NCO_ISA=portable  no kernel of nco's: torch's own operations everywhere
//
// Read once, at the first question; a value outside these is an error naming the variable. No
// path changes a number at the official bits (the AVX2 softmax reproduces torch's bits, checked at
// run time); fast attention (eval.fast_attention) runs at avx512 and avx2, each with its own
// kernels, and falls back to the official path at portable.
#pragma once

namespace nco::model::kernels {

enum class Isa { Portable = 0, Avx2 = 1, Avx512 = 2 };

/// The widest instruction set of this CPU that nco has kernels for.
Isa cpu_isa();

/// cpu_isa() capped by NCO_ISA. Throws nco::ConfigError on an unknown value or on a request the
/// CPU cannot run.
Isa active_isa();

/// "portable", "avx2", "avx512".
const char* isa_name(Isa isa);

}  // namespace nco::model::kernels
