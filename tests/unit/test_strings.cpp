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
