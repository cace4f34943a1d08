#include "io/vrplib.h"

#include <cmath>
#include <map>

#include "core/error.h"
#include "core/strings.h"

namespace nco::io {

namespace {

struct LineCursor {
  std::vector<std::string> lines;
  std::size_t next = 0;
  const std::string& context;

  LineCursor(std::string_view text, const std::string& ctx) : context(ctx) {
    for (auto& l : split(text, '\n')) lines.push_back(std::string(trim(l)));
  }
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw DataError(context + ":" + std::to_string(line + 1) + ": " + what);
  }
};

double number(const LineCursor& c, std::size_t line, std::string_view token, const char* what) {
  const auto v = parse_double(token);
  if (!v || !std::isfinite(*v)) c.fail(line, std::string("bad ") + what + " '" + std::string(token) + "'");
  return *v;
}

int64_t node_id(const LineCursor& c, std::size_t line, std::string_view token) {
  const auto v = parse_int(token);
  if (!v) c.fail(line, "bad node id '" + std::string(token) + "'");
  return *v;
}

}  // namespace

VrplibInstance parse_vrplib(std::string_view text, const std::string& context) {
  LineCursor c(text, context);
  VrplibInstance inst;
  int64_t dimension = -1;
  std::map<int64_t, std::array<double, 2>> coords;
  std::map<int64_t, double> demands;
  std::vector<int64_t> depots;
  std::string section;
  bool have_capacity = false;
  for (std::size_t i = 0; i < c.lines.size(); ++i) {
    const std::string& line = c.lines[i];
    if (line.empty()) continue;
    if (line == "EOF") break;
    const auto colon = line.find(':');
    const std::string word(split_ws(line).front());
    if (ends_with(word, "_SECTION")) {
      section = word;
      if (section != "NODE_COORD_SECTION" && section != "DEMAND_SECTION" && section != "DEPOT_SECTION") {
        c.fail(i, "unsupported section " + section);
      }
      continue;
    }
    if (colon != std::string::npos && section.empty()) {
      const std::string key(trim(std::string_view(line).substr(0, colon)));
      const std::string value(trim(std::string_view(line).substr(colon + 1)));
      if (key == "NAME") inst.name = value;
      else if (key == "DIMENSION") dimension = node_id(c, i, value);
      else if (key == "CAPACITY") inst.capacity = number(c, i, value, "capacity"), have_capacity = true;
      else if (key == "EDGE_WEIGHT_TYPE") inst.edge_weight_type = value;
      else if (key == "DISTANCE") inst.distance_limit = number(c, i, value, "distance");
      else if (key == "SERVICE_TIME") inst.service_time = number(c, i, value, "service time");
      else if (key == "TYPE" && value != "CVRP") c.fail(i, "unsupported TYPE " + value + " (only CVRP)");
      continue;  // COMMENT and other informative keys
    }
    const auto tokens = split_ws(line);
    if (section == "NODE_COORD_SECTION") {
      if (tokens.size() != 3) c.fail(i, "a coordinate line needs 'id x y'");
      coords[node_id(c, i, tokens[0])] = {number(c, i, tokens[1], "x"), number(c, i, tokens[2], "y")};
    } else if (section == "DEMAND_SECTION") {
      if (tokens.size() != 2) c.fail(i, "a demand line needs 'id demand'");
      demands[node_id(c, i, tokens[0])] = number(c, i, tokens[1], "demand");
    } else if (section == "DEPOT_SECTION") {
      for (auto t : tokens) {
        const int64_t id = node_id(c, i, t);
        if (id == -1) section.clear();
        else depots.push_back(id);
      }
    } else {
      c.fail(i, "unexpected line outside any section");
    }
  }
  if (inst.edge_weight_type != "EUC_2D") {
    throw DataError(context + ": EDGE_WEIGHT_TYPE '" + inst.edge_weight_type + "' is not supported (only EUC_2D)");
  }
  if (dimension < 2) throw DataError(context + ": missing or bad DIMENSION");
  if (!have_capacity || inst.capacity <= 0) throw DataError(context + ": missing or non-positive CAPACITY");
  if (static_cast<int64_t>(coords.size()) != dimension || static_cast<int64_t>(demands.size()) != dimension) {
    throw DataError(context + ": DIMENSION " + std::to_string(dimension) + " but " + std::to_string(coords.size()) +
                    " coordinates and " + std::to_string(demands.size()) + " demands");
  }
  if (depots.size() != 1) throw DataError(context + ": expected exactly one depot, got " + std::to_string(depots.size()));
  const int64_t depot = depots.front();
  if (!coords.count(depot)) throw DataError(context + ": depot " + std::to_string(depot) + " has no coordinates");
  inst.coords.push_back(coords[depot]);
  inst.demands.push_back(demands[depot]);
  for (const auto& [id, xy] : coords) {
    if (id == depot) continue;
    if (!demands.count(id)) throw DataError(context + ": node " + std::to_string(id) + " has no demand");
    inst.coords.push_back(xy);
    inst.demands.push_back(demands[id]);
  }
  return inst;
}

VrplibSolution parse_vrplib_solution(std::string_view text, const std::string& context) {
  LineCursor c(text, context);
  VrplibSolution sol;
  for (std::size_t i = 0; i < c.lines.size(); ++i) {
    const std::string& line = c.lines[i];
    if (line.empty()) continue;
    if (starts_with(line, "Route")) {
      const auto colon = line.find(':');
      if (colon == std::string::npos) c.fail(i, "a route line needs 'Route #k: nodes...'");
      std::vector<int64_t> route;
      for (auto t : split_ws(std::string_view(line).substr(colon + 1))) {
        const int64_t id = node_id(c, i, t);
        if (id <= 0) c.fail(i, "customer ids in a route must be positive, got " + std::to_string(id));
        route.push_back(id);
      }
      sol.routes.push_back(std::move(route));
    } else if (starts_with(line, "Cost")) {
      const auto tokens = split_ws(line);
      if (tokens.size() != 2) c.fail(i, "a cost line needs 'Cost value'");
      sol.cost = number(c, i, tokens[1], "cost");
    } else {
      c.fail(i, "unexpected line in a solution file");
    }
  }
  if (sol.routes.empty()) throw DataError(context + ": no routes");
  return sol;
}

std::string write_vrplib_solution(const VrplibSolution& solution) {
  std::string out;
  for (std::size_t r = 0; r < solution.routes.size(); ++r) {
    out += "Route #" + std::to_string(r + 1) + ":";
    for (const int64_t id : solution.routes[r]) out += " " + std::to_string(id);
    out += "\n";
  }
  if (solution.cost) out += "Cost " + format_double(*solution.cost) + "\n";
  return out;
}

}  // namespace nco::io
