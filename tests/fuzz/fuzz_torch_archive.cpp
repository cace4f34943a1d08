// Fuzzes the PyTorch archive reader: any input must parse or raise nco::Error.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "io/torch_archive.h"

namespace {

void visit(const nco::io::TorchArchiveReader& archive, const nco::io::pickle::Value& v, int depth) {
  if (depth > 8) return;
  if (nco::io::TorchArchiveReader::is_tensor(v)) {
    try {
      (void)archive.tensor(v, "t");
    } catch (const nco::Error&) {
    }
    return;
  }
  for (const auto& [k, value] : v.entries) visit(archive, *value, depth + 1);
  for (const auto* item : v.items) visit(archive, *item, depth + 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const nco::io::TorchArchiveReader archive(std::string(reinterpret_cast<const char*>(data), size), "fuzz.pt");
    visit(archive, archive.root(), 0);
  } catch (const nco::Error&) {
  }
  return 0;
}
