#include <catch2/catch.hpp>

#include <dirent.h>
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
