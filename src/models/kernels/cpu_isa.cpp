#include "models/kernels/cpu_isa.h"

#include <cstdlib>
#include <string>

#include "core/error.h"

namespace nco::model::kernels {

namespace {

Isa requested_isa(Isa available) {
  const char* raw = std::getenv("NCO_ISA");
  const std::string value = raw ? raw : "";
  if (value.empty() || value == "auto") return available;
  Isa wanted;
  if (value == "portable") wanted = Isa::Portable;
  else if (value == "avx2") wanted = Isa::Avx2;
  else if (value == "avx512") wanted = Isa::Avx512;
  else throw ConfigError("NCO_ISA='" + value + "': expected auto, avx512, avx2 or portable");
  if (static_cast<int>(wanted) > static_cast<int>(available)) {
    throw ConfigError("NCO_ISA=" + value + ": this CPU runs at most " + isa_name(available));
  }
  return wanted;
}

}  // namespace

Isa cpu_isa() {
  __builtin_cpu_init();  // may run before libgcc's constructor did (a static initializer asking)
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) return Isa::Avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Isa::Avx2;
  return Isa::Portable;
}

Isa active_isa() {
  static const Isa isa = requested_isa(cpu_isa());
  return isa;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::Portable: return "portable";
    case Isa::Avx2: return "avx2";
    case Isa::Avx512: return "avx512";
  }
  return "portable";
}

}  // namespace nco::model::kernels
