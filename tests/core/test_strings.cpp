#include <catch2/catch.hpp>

#include <cmath>

#include "core/strings.h"

using namespace nco;

TEST_CASE("edit distance counts insertions, deletions and substitutions") {
  CHECK(edit_distance("", "") == 0);
  CHECK(edit_distance("abc", "abc") == 0);
  CHECK(edit_distance("batch_size", "bacth_size") == 2);  // a transposition is two edits
  CHECK(edit_distance("kitten", "sitting") == 3);
  CHECK(edit_distance("", "abc") == 3);
}

TEST_CASE("nearest suggests only plausible typos") {
  const std::vector<std::string> keys{"train.batch_size", "train.lr", "env.size"};
  CHECK(nearest("train.bacth_size", keys) == "train.batch_size");
  CHECK(nearest("env.sise", keys) == "env.size");
  CHECK_FALSE(nearest("completely.different", keys).has_value());
  CHECK(did_you_mean("train.lrr", keys) == " (did you mean 'train.lr'?)");
}

TEST_CASE("strict number parsing rejects trailing garbage") {
  CHECK(parse_int("42") == 42);
  CHECK(parse_int(" -7 ") == -7);
  CHECK_FALSE(parse_int("4.2").has_value());
  CHECK_FALSE(parse_int("12abc").has_value());
  CHECK(parse_double("1e-5") == Approx(1e-5));
  CHECK(std::isinf(*parse_double("inf")));
  CHECK_FALSE(parse_double("1.5x").has_value());
  CHECK_FALSE(parse_double("").has_value());
}

TEST_CASE("format_double round-trips") {
  for (double v : {0.1, 1.0 / 3.0, 1e-17, 123456789.125, -2.5}) CHECK(std::stod(format_double(v)) == v);
  CHECK(format_double(0.5) == "0.5");
}

TEST_CASE("split, join, trim and case helpers") {
  CHECK(split("a,b,,c", ',') == std::vector<std::string>{"a", "b", "", "c"});
  CHECK(join({"x", "y"}, ", ") == "x, y");
  CHECK(trim("  a b \t\n") == "a b");
  CHECK(split_ws(" 1  2\t3 ").size() == 3);
  CHECK(to_upper("ovrpbltw") == "OVRPBLTW");
  CHECK(ends_with("file.npz", ".npz"));
  CHECK_FALSE(starts_with("ab", "abc"));
}

#include "core/sha256.h"

TEST_CASE("SHA-256 test vectors") {
  CHECK(Sha256().hex() == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  Sha256 abc;
  abc.update("abc");
  CHECK(abc.hex() == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  Sha256 two_blocks;
  two_blocks.update("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq");
  CHECK(two_blocks.hex() == "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 million;
  const std::string chunk(1000, 'a');
  for (int i = 0; i < 1000; ++i) million.update(chunk);
  CHECK(million.hex() == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}
