// Fuzzes the pickle reader and the MVMoE formats on top of it: any input must either parse or
// raise nco::Error, never crash, hang or leak.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "problem/mvmoe_files.h"
#include "io/pickle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto doc = nco::io::pickle::Document::parse(bytes, "fuzz.pkl");
    (void)nco::io::pickle::describe(doc.root());
  } catch (const nco::Error&) {
  }
  // The first input byte picks the variant, so every record layout gets exercised.
  const auto& variants = nco::protocol_variants(nco::Protocol::Mvmoe);
  const nco::Variant variant = variants[size ? data[0] % variants.size() : 0];
  try {
    (void)nco::read_mvmoe_instances(bytes, "fuzz.pkl", variant);
  } catch (const nco::Error&) {
  }
  try {
    (void)nco::read_mvmoe_solutions(bytes, "fuzz.pkl");
  } catch (const nco::Error&) {
  }
  return 0;
}
