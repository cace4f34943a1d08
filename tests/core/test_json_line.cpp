// JSON Lines as nco-bench writes and reads them.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/error.h"
#include "core/json_line.h"

using namespace nco;

TEST_CASE("a flat JSON line round-trips strings, numbers and booleans in insertion order") {
  JsonLine line;
  line.add("workload", "train mtpomo \"pre\"\n").add("n", int64_t{50}).add("s", 1.25).add("ok", true).add("nan", std::nan(""));
  const std::string text = line.str();
  CHECK(text == "{\"workload\": \"train mtpomo \\\"pre\\\"\\n\", \"n\": 50, \"s\": 1.25, \"ok\": true, \"nan\": null}");
  const auto back = parse_json_line(text, "x");
  CHECK(json_string(back, "workload") == "train mtpomo \"pre\"\n");
  CHECK(json_number(back, "n", 0) == 50);
  CHECK(json_number(back, "s", 0) == 1.25);
  CHECK(std::get<bool>(back.at("ok")));
  CHECK(json_number(back, "nan", -1) == -1);  // null reads as absent
  CHECK(json_number(back, "missing", 7) == 7);
  CHECK(json_string(back, "n").empty());
}

TEST_CASE("malformed JSON lines are refused with the origin and column") {
  CHECK_THROWS_WITH(parse_json_line("{\"a\": 1", "f.jsonl:3"), Catch::Contains("f.jsonl:3") && Catch::Contains("column 8"));
  CHECK_THROWS_WITH(parse_json_line("{\"a\": [1]}", "f"), Catch::Contains("nested"));
  CHECK_THROWS_WITH(parse_json_line("{\"a\": 1} x", "f"), Catch::Contains("text after the object"));
  CHECK_THROWS_AS(parse_json_line("", "f"), DataError);
  CHECK(parse_json_line("  {}  ", "f").empty());
}
