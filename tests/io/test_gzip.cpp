// gzip files of committed results: what is written reads back, the same text gives the same
// bytes, gzip(1) reads ours and we read its, and damage is a DataError naming the file.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/gzip.h"
#include "support/temp_dir.h"

using namespace nco;

namespace {

std::string sample_text() {
  std::string text = "dataset,index,obj,ref_obj,gap_pct\n";
  for (int i = 0; i < 5000; ++i) text += "CVRP50," + std::to_string(i) + ",10." + std::to_string(i % 97) + ",9.5,5.26\n";
  return text;
}

}  // namespace

TEST_CASE("gzip: round trip, deterministic bytes, compression") {
  const std::string text = sample_text();
  const std::string packed = gzip_compress(text);
  CHECK(is_gzip(packed));
  CHECK(packed.size() * 4 < text.size());
  CHECK(gzip_decompress(packed, "x.gz") == text);
  CHECK(gzip_compress(text) == packed);  // same text, same bytes (no time stamp, no name)
  CHECK(packed.substr(4, 4) == std::string(4, '\0'));  // MTIME = 0
  CHECK(gzip_decompress(gzip_compress(""), "empty.gz").empty());
  // Members concatenated (cat a.gz b.gz) read as one text.
  CHECK(gzip_decompress(gzip_compress("a,b\n") + gzip_compress("1,2\n"), "cat.gz") == "a,b\n1,2\n");
}

TEST_CASE("gzip: files that gzip(1) reads and writes") {
  nco::test::TempDir dir;
  const std::string text = sample_text();
  write_gzip_file_atomic(dir.file("ours.csv.gz"), text);
  CHECK(read_maybe_gzip_file(dir.file("ours.csv.gz")) == text);
  write_file_atomic(dir.file("plain.csv"), text);
  CHECK(read_maybe_gzip_file(dir.file("plain.csv")) == text);  // not gzip: as it is
  if (std::system("command -v gzip > /dev/null 2>&1") != 0) return;
  REQUIRE(std::system(("gzip -dc " + dir.file("ours.csv.gz") + " > " + dir.file("back.csv")).c_str()) == 0);
  CHECK(read_file(dir.file("back.csv")) == text);
  REQUIRE(std::system(("gzip -c " + dir.file("plain.csv") + " > " + dir.file("theirs.gz")).c_str()) == 0);
  CHECK(read_maybe_gzip_file(dir.file("theirs.gz")) == text);
}

TEST_CASE("gzip: damaged or truncated data is a DataError naming the file") {
  const std::string packed = gzip_compress(sample_text());
  CHECK_THROWS_WITH(gzip_decompress(packed.substr(0, packed.size() / 2), "half.csv.gz"), Catch::Contains("half.csv.gz: truncated"));
  std::string flipped = packed;
  flipped[packed.size() / 2] = static_cast<char>(flipped[packed.size() / 2] ^ 0x55);
  CHECK_THROWS_AS(gzip_decompress(flipped, "flipped.csv.gz"), DataError);
  CHECK_THROWS_WITH(gzip_decompress("plain text", "p.csv"), Catch::Contains("p.csv: not a gzip file"));
}
