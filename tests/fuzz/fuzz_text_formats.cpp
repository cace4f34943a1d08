// Fuzzes the VRPLIB (.vrp, .sol) and Solomon readers.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "io/solomon.h"
#include "io/vrplib.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)nco::io::parse_vrplib(text, "fuzz.vrp");
  } catch (const nco::Error&) {
  }
  try {
    (void)nco::io::parse_vrplib_solution(text, "fuzz.sol");
  } catch (const nco::Error&) {
  }
  try {
    (void)nco::io::parse_solomon(text, "fuzz.txt");
  } catch (const nco::Error&) {
  }
  return 0;
}
