// Fuzzes the zip, .npy and RL4CO readers: any input must parse or raise nco::Error.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "problem/rl4co_files.h"
#include "io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    (void)nco::io::parse_npy(bytes, "fuzz.npy");
  } catch (const nco::Error&) {
  }
  try {
    const auto file = nco::io::NpzFile::from_bytes(bytes, "fuzz.npz");
    for (const auto& name : file.names()) {
      try {
        (void)file.get(name).as_doubles();
      } catch (const nco::Error&) {
      }
    }
    try {
      (void)nco::read_rl4co_instances(file, nco::Protocol::RouteFinder);
    } catch (const nco::Error&) {
    }
    try {
      (void)nco::read_rl4co_solutions(file);
    } catch (const nco::Error&) {
    }
  } catch (const nco::Error&) {
  }
  return 0;
}
