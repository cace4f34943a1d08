#include "problem/variant.h"

#include <ostream>

#include "core/error.h"
#include "core/strings.h"

namespace nco {

std::string Variant::name() const {
  if (!open && !backhaul && !limit && !tw) return "CVRP";
  std::string s = open ? "OVRP" : "VRP";
  if (backhaul) s += mixed ? "MB" : "B";
  if (limit) s += "L";
  if (tw) s += "TW";
  return s;
}

std::string Variant::paper_name() const {
  std::string s = open ? "OCVRP" : "CVRP";
  if (backhaul) s += mixed ? "MB" : "B";
  if (limit) s += "L";
  if (tw) s += "TW";
  return s;
}

namespace {

std::vector<std::string> all_names() {
  std::vector<std::string> names;
  for (const auto& v : protocol_variants(Protocol::RouteFinder)) {
    names.push_back(v.name());
    names.push_back(v.paper_name());
  }
  return names;
}

[[noreturn]] void bad_name(std::string_view input) {
  throw ConfigError("unknown VRP variant '" + std::string(input) + "'" + did_you_mean(to_upper(input), all_names()) +
                    "; a name is [O][C]VRP followed by any of B (or MB), L, TW in that order, e.g. CVRP, OVRPBLTW, "
                    "OCVRPMBTW");
}

}  // namespace

Variant Variant::parse(std::string_view input) {
  const std::string s = to_upper(trim(input));
  std::string_view rest(s);
  Variant v;
  if (starts_with(rest, "O")) {
    v.open = true;
    rest.remove_prefix(1);
  }
  const bool explicit_c = starts_with(rest, "C");
  if (explicit_c) rest.remove_prefix(1);
  if (!starts_with(rest, "VRP")) bad_name(input);
  rest.remove_prefix(3);
  if (starts_with(rest, "MB")) {
    v.backhaul = v.mixed = true;
    rest.remove_prefix(2);
  } else if (starts_with(rest, "B")) {
    v.backhaul = true;
    rest.remove_prefix(1);
  }
  if (starts_with(rest, "L")) {
    v.limit = true;
    rest.remove_prefix(1);
  }
  if (starts_with(rest, "TW")) {
    v.tw = true;
    rest.remove_prefix(2);
  }
  if (!rest.empty()) bad_name(input);
  // Plain "VRP" and "OVRP"-style names need either the C or a constraint: "VRP" alone is not a
  // variant of either protocol, while "OVRP" (MVMoE) and "OCVRP" (paper) both are.
  if (!explicit_c && !v.open && !v.backhaul && !v.limit && !v.tw) bad_name(input);
  return v;
}

std::ostream& operator<<(std::ostream& os, const Variant& v) { return os << v.name(); }

const std::vector<Variant>& protocol_variants(Protocol p) {
  static const std::vector<Variant> mvmoe = [] {
    std::vector<Variant> out;
    for (const char* n : {"CVRP", "OVRP", "VRPB", "VRPL", "VRPTW", "OVRPTW", "OVRPB", "OVRPL", "VRPBL", "VRPBTW",
                          "VRPLTW", "OVRPBL", "OVRPBTW", "OVRPLTW", "VRPBLTW", "OVRPBLTW"}) {
      out.push_back(Variant::parse(n));
    }
    return out;
  }();
  static const std::vector<Variant> routefinder = [] {
    std::vector<Variant> out = mvmoe;
    for (const char* n : {"VRPMB", "OVRPMB", "VRPMBL", "VRPMBTW", "OVRPMBL", "OVRPMBTW", "VRPMBLTW", "OVRPMBLTW"}) {
      out.push_back(Variant::parse(n));
    }
    return out;
  }();
  return p == Protocol::Mvmoe ? mvmoe : routefinder;
}

const std::vector<Variant>& mvmoe_training_variants() {
  static const std::vector<Variant> six = [] {
    std::vector<Variant> out;
    for (const char* n : {"CVRP", "OVRP", "VRPB", "VRPL", "VRPTW", "OVRPTW"}) out.push_back(Variant::parse(n));
    return out;
  }();
  return six;
}

void require_variant_in(const Variant& v, Protocol p) {
  if (p == Protocol::Mvmoe && v.mixed) {
    throw ConfigError("variant " + v.name() +
                      " does not exist in the mvmoe protocol (its backhauls already mix freely; mixed backhauls "
                      "are a routefinder-protocol variant)");
  }
}

}  // namespace nco
