#include "io/solomon.h"

#include <cmath>

#include "core/error.h"
#include "core/strings.h"

namespace nco::io {

SolomonInstance parse_solomon(std::string_view text, const std::string& context) {
  const auto lines = split(text, '\n');
  auto fail = [&](std::size_t line, const std::string& what) -> void {
    throw DataError(context + ":" + std::to_string(line + 1) + ": " + what);
  };
  SolomonInstance inst;
  enum { kName, kSeekVehicle, kVehicleRow, kSeekCustomers, kRows } state = kName;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = trim(lines[i]);
    if (line.empty()) continue;
    const auto tokens = split_ws(line);
    switch (state) {
      case kName:
        inst.name = std::string(line);
        state = kSeekVehicle;
        break;
      case kSeekVehicle:
        if (line == "VEHICLE") state = kVehicleRow;
        else fail(i, "expected the VEHICLE section");
        break;
      case kVehicleRow: {
        if (starts_with(line, "NUMBER")) break;  // column titles
        const auto n = tokens.size() == 2 ? parse_int(tokens[0]) : std::nullopt;
        const auto cap = tokens.size() == 2 ? parse_double(tokens[1]) : std::nullopt;
        if (!n || !cap || *cap <= 0) fail(i, "expected 'vehicles capacity'");
        inst.vehicles = static_cast<int>(*n);
        inst.capacity = *cap;
        state = kSeekCustomers;
        break;
      }
      case kSeekCustomers:
        if (line == "CUSTOMER") state = kRows;
        else fail(i, "expected the CUSTOMER section");
        break;
      case kRows: {
        if (starts_with(line, "CUST")) break;  // column titles
        if (tokens.size() != 7) fail(i, "a customer row needs 7 numbers, got " + std::to_string(tokens.size()));
        double v[7];
        for (int k = 0; k < 7; ++k) {
          const auto d = parse_double(tokens[k]);
          if (!d || !std::isfinite(*d)) fail(i, "bad number '" + std::string(tokens[k]) + "'");
          v[k] = *d;
        }
        if (v[0] != static_cast<double>(inst.nodes.size())) {
          fail(i, "customer number " + format_double(v[0]) + " out of sequence (expected " +
                      std::to_string(inst.nodes.size()) + ")");
        }
        inst.nodes.push_back({v[1], v[2], v[3], v[4], v[5], v[6]});
        break;
      }
    }
  }
  if (state != kRows || inst.nodes.size() < 2) throw DataError(context + ": not a Solomon instance (no customer rows)");
  return inst;
}

}  // namespace nco::io
