// The architecture as the build states it: every folder of src/ is the library nco_<folder> of
// CMakeLists.txt, and its files include only their own library's headers and those of the
// libraries it links (directly or through them). Libraries that do not link torch include none
// of it. Inside a library, subfolders form no cycle of includes. docs/ARCHITECTURE.md draws the
// same link graph, line for line.
#include <catch2/catch.hpp>

#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/strings.h"

using namespace nco;

namespace {

const std::string kSource = NCO_SOURCE_DIR;

struct Library {
  std::set<std::string> links;  ///< direct links to other nco libraries ("models", ...)
  bool torch = false;           ///< links torch itself
};

/// nco_library(name [TORCH] LINKS ...) calls of CMakeLists.txt; nco_torch_target marks torch use.
std::map<std::string, Library> libraries_of_cmake() {
  const std::string text = read_file(kSource + "/CMakeLists.txt");
  std::map<std::string, Library> out;
  const std::regex call(R"(nco_library\((\w+)([^)]*)\))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), call); it != std::sregex_iterator(); ++it) {
    Library lib;
    std::istringstream words((*it)[2].str());
    for (std::string w; words >> w;) {
      if (starts_with(w, "nco_")) lib.links.insert(w.substr(4));
      if (w == "${TORCH_LIBRARIES}") lib.torch = true;
    }
    out[(*it)[1].str()] = lib;
  }
  return out;
}

std::set<std::string> closure(const std::map<std::string, Library>& libs, const std::string& name) {
  std::set<std::string> seen;
  std::function<void(const std::string&)> visit = [&](const std::string& n) {
    for (const auto& l : libs.at(n).links) {
      if (seen.insert(l).second) visit(l);
    }
  };
  visit(name);
  return seen;
}

bool links_torch(const std::map<std::string, Library>& libs, const std::string& name) {
  if (libs.at(name).torch) return true;
  for (const auto& l : closure(libs, name)) {
    if (libs.at(l).torch) return true;
  }
  return false;
}

/// Quoted includes of ours: "folder/..." paths.
std::vector<std::string> includes_of(const std::string& text) {
  std::vector<std::string> out;
  const std::regex inc(R"re(#include "([^"]+)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), inc); it != std::sregex_iterator(); ++it) {
    out.push_back((*it)[1].str());
  }
  return out;
}

/// "models/query/carm.cpp" -> "models/query"; "models/model.h" -> "models".
std::string unit_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return path.substr(0, slash);
}

}  // namespace

TEST_CASE("every folder of src/ is one library, and files include only what their library links") {
  const auto libs = libraries_of_cmake();
  REQUIRE(libs.size() >= 10);
  const std::string src = kSource + "/src";
  std::set<std::string> folders;
  for (const auto& e : std::filesystem::directory_iterator(src)) {
    if (e.is_directory()) folders.insert(e.path().filename().string());
  }
  for (const auto& f : folders) {
    INFO("src/" << f);
    CHECK(libs.count(f) == 1);
  }
  for (const auto& [name, lib] : libs) {
    INFO("nco_" << name);
    CHECK(folders.count(name) == 1);
    for (const auto& l : lib.links) CHECK(libs.count(l) == 1);
  }
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(src)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".cpp" && ext != ".h") continue;
    ++files;
    const std::string rel = std::filesystem::relative(e.path(), src).string();
    const std::string lib = rel.substr(0, rel.find('/'));
    if (!libs.count(lib)) continue;  // reported above
    const auto allowed = closure(libs, lib);
    const std::string text = read_file(e.path().string());
    if (!links_torch(libs, lib)) {
      INFO(rel << " is in nco_" << lib << ", which does not link torch");
      CHECK(text.find("#include <torch") == std::string::npos);
      CHECK(text.find("#include <ATen") == std::string::npos);
      CHECK(text.find("#include <c10") == std::string::npos);
    }
    for (const auto& inc : includes_of(text)) {
      const auto slash = inc.find('/');
      if (slash == std::string::npos) continue;
      const std::string target = inc.substr(0, slash);
      if (!libs.count(target)) continue;  // not one of ours (e.g. "support/...", "apps/...")
      INFO(rel << " includes " << inc);
      CHECK((target == lib || allowed.count(target) == 1));
    }
  }
  CHECK(files > 100);
}

TEST_CASE("the subfolders of a library include each other without a cycle") {
  // A unit is a library's top folder or one of its subfolders; an edge is an include between two
  // units of the same library.
  const std::string src = kSource + "/src";
  std::map<std::string, std::set<std::string>> edges;
  for (const auto& e : std::filesystem::recursive_directory_iterator(src)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".cpp" && ext != ".h") continue;
    const std::string rel = std::filesystem::relative(e.path(), src).string();
    const std::string from = unit_of(rel);
    for (const auto& inc : includes_of(read_file(e.path().string()))) {
      if (inc.find('/') == std::string::npos) continue;
      const std::string to = unit_of(inc);
      const bool same_library = to.substr(0, to.find('/')) == from.substr(0, from.find('/'));
      if (same_library && to != from) edges[from].insert(to);
    }
  }
  CHECK_FALSE(edges.empty());
  // Depth-first search for a back edge.
  std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
  std::vector<std::string> stack;
  std::string cycle;
  std::function<void(const std::string&)> visit = [&](const std::string& u) {
    state[u] = 1;
    stack.push_back(u);
    for (const auto& v : edges[u]) {
      if (!cycle.empty()) return;
      if (state[v] == 1) {
        cycle = join(stack, " -> ") + " -> " + v;
      } else if (state[v] == 0) {
        visit(v);
      }
    }
    stack.pop_back();
    state[u] = 2;
  };
  for (const auto& [u, targets] : edges) {
    if (state[u] == 0) visit(u);
  }
  INFO("include cycle: " << cycle);
  CHECK(cycle.empty());
}

TEST_CASE("docs/ARCHITECTURE.md draws the link graph of CMakeLists.txt") {
  // The picture's lines "nco_x -> nco_y nco_z  what it holds" between the markers, one per library.
  const std::string doc = read_file(kSource + "/docs/ARCHITECTURE.md");
  const auto begin = doc.find("<!-- link graph -->"), end = doc.find("<!-- /link graph -->");
  REQUIRE(begin != std::string::npos);
  REQUIRE(end != std::string::npos);
  std::map<std::string, std::set<std::string>> drawn;
  for (const auto& line : split(doc.substr(begin, end - begin), '\n')) {
    const auto arrow = line.find(" -> ");
    if (arrow == std::string::npos || starts_with(trim(line), "<!--")) continue;
    std::istringstream left(line.substr(0, arrow)), right(line.substr(arrow + 4));
    std::string from;
    left >> from;
    auto& to = drawn[from];
    for (std::string w; right >> w;) {
      if (starts_with(w, "nco_")) to.insert(w);  // the rest of the line says what the library holds
    }
  }
  std::map<std::string, std::set<std::string>> built;
  for (const auto& [name, lib] : libraries_of_cmake()) {
    auto& to = built["nco_" + name];
    for (const auto& l : lib.links) to.insert("nco_" + l);
  }
  auto text = [](const std::map<std::string, std::set<std::string>>& graph) {
    std::string out;
    for (const auto& [from, to] : graph) out += from + " -> " + join(std::vector<std::string>(to.begin(), to.end()), " ") + "\n";
    return out;
  };
  CHECK(text(drawn) == text(built));
}
