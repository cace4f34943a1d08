#include <catch2/catch.hpp>

#include <dirent.h>

#include <filesystem>
#include <map>
#include <sys/stat.h>

#include "core/atomic_file.h"
#include "core/csv.h"
#include "core/error.h"
#include "support/temp_dir.h"

using namespace nco;
using nco::test::TempDir;

namespace {
int entries_in(const std::string& dir) {
  int n = 0;
  DIR* d = ::opendir(dir.c_str());
  while (dirent* e = ::readdir(d)) n += e->d_name[0] != '.';
  ::closedir(d);
  return n;
}
}  // namespace

TEST_CASE("atomic writes replace the file and leave no temporary behind") {
  TempDir dir;
  const auto path = dir.file("out.txt");
  write_file_atomic(path, "first");
  write_file_atomic(path, "second version");
  CHECK(read_file(path) == "second version");
  CHECK(entries_in(dir.path()) == 1);
  struct stat st{};
  ::stat(path.c_str(), &st);
  CHECK((st.st_mode & 0444) != 0);  // readable, not mkstemp's 0600-only
}

TEST_CASE("atomic write into a missing directory is an error that names the path") {
  TempDir dir;
  const auto path = dir.file("no/such/dir/out.txt");
  CHECK_THROWS_WITH(write_file_atomic(path, "x"), Catch::Contains(path));
}

TEST_CASE("reading a missing file or a directory is a data error naming it") {
  TempDir dir;
  CHECK_THROWS_AS(read_file(dir.file("missing.bin")), DataError);
  CHECK_THROWS_WITH(read_file(dir.file("missing.bin")), Catch::Contains("missing.bin"));
  CHECK_THROWS_WITH(read_file(dir.path()), Catch::Contains("is a directory"));
}

TEST_CASE("CSV fields are quoted only when needed") {
  CsvTable t({"name", "value"});
  t.add_row({"plain", "1.5"});
  t.add_row({"has,comma", "say \"hi\""});
  CHECK(t.to_string() == "name,value\nplain,1.5\n\"has,comma\",\"say \"\"hi\"\"\"\n");
  CHECK_THROWS_AS(t.add_row({"only one"}), Error);
  TempDir dir;
  t.write(dir.file("t.csv"));
  CHECK(read_file(dir.file("t.csv")) == t.to_string());
}

TEST_CASE("no test case name holds a semicolon, which CMake would split into names that match no test and pass") {
  // catch_discover_tests registers each TEST_CASE by name in a CMake list, where ';' separates
  // items: such a case would never run under ctest, and its fragments would pass without testing.
  const std::string dir = std::string(NCO_SOURCE_DIR) + "/tests";
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".cpp") continue;
    ++files;
    const std::string text = nco::read_file(entry.path().string());
    for (std::size_t at = text.find("TEST_CASE(\""); at != std::string::npos; at = text.find("TEST_CASE(\"", at + 1)) {
      const std::size_t start = at + 11, end = text.find('"', start);
      const std::string name = text.substr(start, end - start);
      INFO(entry.path().filename().string() << ": " << name);
      CHECK(name.find(';') == std::string::npos);
    }
  }
  CHECK(files > 10);
}
