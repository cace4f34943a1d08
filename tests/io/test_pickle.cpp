#include <catch2/catch.hpp>

#include <string>

#include "core/error.h"
#include "io/pickle.h"

using namespace nco;
using namespace nco::io::pickle;

namespace {

template <std::size_t N>
std::string bytes(const char (&literal)[N]) {
  return std::string(literal, N - 1);  // keeps embedded NULs
}

// pickle.dumps(([[0.5, 0.25]], [1, -2, 300, 70000, 2**40], 'ab', True, None, {'k': 3}, (1,), b'xy'), protocol=5)
const std::string kMixedP5 = bytes(
    "\x80\x05\x95\x51\x00\x00\x00\x00\x00\x00\x00\x28\x5d\x94\x5d\x94\x28\x47\x3f\xe0\x00\x00\x00\x00\x00\x00\x47\x3f"
    "\xd0\x00\x00\x00\x00\x00\x00\x65\x61\x5d\x94\x28\x4b\x01\x4a\xfe\xff\xff\xff\x4d\x2c\x01\x4a\x70\x11\x01\x00\x8a"
    "\x06\x00\x00\x00\x00\x00\x01\x65\x8c\x02\x61\x62\x94\x88\x4e\x7d\x94\x8c\x01\x6b\x94\x4b\x03\x73\x4b\x01\x85\x94"
    "\x43\x02\x78\x79\x94\x74\x94\x2e");

// pickle.dumps([(np.float64(1.5), [3, 0, 1])], protocol=5): a reference-solution record.
const std::string kSolutionP5 = bytes(
    "\x80\x05\x95\x78\x00\x00\x00\x00\x00\x00\x00\x5d\x94\x8c\x15\x6e\x75\x6d\x70\x79\x2e\x63\x6f\x72\x65\x2e\x6d\x75"
    "\x6c\x74\x69\x61\x72\x72\x61\x79\x94\x8c\x06\x73\x63\x61\x6c\x61\x72\x94\x93\x94\x8c\x05\x6e\x75\x6d\x70\x79\x94"
    "\x8c\x05\x64\x74\x79\x70\x65\x94\x93\x94\x8c\x02\x66\x38\x94\x89\x88\x87\x94\x52\x94\x28\x4b\x03\x8c\x01\x3c\x94"
    "\x4e\x4e\x4e\x4a\xff\xff\xff\xff\x4a\xff\xff\xff\xff\x4b\x00\x74\x94\x62\x43\x08\x00\x00\x00\x00\x00\x00\xf8\x3f"
    "\x94\x86\x94\x52\x94\x5d\x94\x28\x4b\x03\x4b\x00\x4b\x01\x65\x86\x94\x61\x2e");

// pickle.dumps(np.float64(1.5), protocol=2): the bytes travel as _codecs.encode(str, 'latin1').
const std::string kNumpyP2 = bytes(
    "\x80\x02\x63\x6e\x75\x6d\x70\x79\x2e\x63\x6f\x72\x65\x2e\x6d\x75\x6c\x74\x69\x61\x72\x72\x61\x79\x0a\x73\x63\x61"
    "\x6c\x61\x72\x0a\x71\x00\x63\x6e\x75\x6d\x70\x79\x0a\x64\x74\x79\x70\x65\x0a\x71\x01\x58\x02\x00\x00\x00\x66\x38"
    "\x71\x02\x89\x88\x87\x71\x03\x52\x71\x04\x28\x4b\x03\x58\x01\x00\x00\x00\x3c\x71\x05\x4e\x4e\x4e\x4a\xff\xff\xff"
    "\xff\x4a\xff\xff\xff\xff\x4b\x00\x74\x71\x06\x62\x63\x5f\x63\x6f\x64\x65\x63\x73\x0a\x65\x6e\x63\x6f\x64\x65\x0a"
    "\x71\x07\x58\x09\x00\x00\x00\x00\x00\x00\x00\x00\x00\xc3\xb8\x3f\x71\x08\x58\x06\x00\x00\x00\x6c\x61\x74\x69\x6e"
    "\x31\x71\x09\x86\x71\x0a\x52\x71\x0b\x86\x71\x0c\x52\x71\x0d\x2e");

// pickle.dumps(collections.OrderedDict([('a', 1.0), ('b', [2])]), protocol=2): how torch state dicts arrive.
const std::string kOrderedDictP2 = bytes(
    "\x80\x02\x63\x63\x6f\x6c\x6c\x65\x63\x74\x69\x6f\x6e\x73\x0a\x4f\x72\x64\x65\x72\x65\x64\x44\x69\x63\x74\x0a\x71"
    "\x00\x29\x52\x71\x01\x28\x58\x01\x00\x00\x00\x61\x71\x02\x47\x3f\xf0\x00\x00\x00\x00\x00\x00\x58\x01\x00\x00\x00"
    "\x62\x71\x03\x5d\x71\x04\x4b\x02\x61\x75\x2e");

// pickle.dumps([1, [2, 3]], protocol=0): the text opcodes.
const std::string kTextP0 = "(lp0\nI1\na(lp1\nI2\naI3\naa.";

}  // namespace

TEST_CASE("protocol 5 values of every basic kind") {
  const Document doc = Document::parse(kMixedP5, "mixed.pkl");
  const auto& t = sequence(doc.root(), 8, "root");
  const auto& xy = sequence(*sequence(*t[0], 1, "depot")[0], 2, "xy");
  CHECK(number(*xy[0], "x") == 0.5);
  CHECK(number(*xy[1], "y") == 0.25);
  const auto& ints = sequence(*t[1], 5, "ints");
  CHECK(integer(*ints[0], "") == 1);
  CHECK(integer(*ints[1], "") == -2);
  CHECK(integer(*ints[2], "") == 300);
  CHECK(integer(*ints[3], "") == 70000);
  CHECK(integer(*ints[4], "") == (int64_t{1} << 40));
  CHECK(t[2]->kind == Kind::Str);
  CHECK(t[2]->text == "ab");
  CHECK(t[3]->kind == Kind::Bool);
  CHECK(t[3]->boolean);
  CHECK(t[4]->kind == Kind::None);
  REQUIRE(t[5]->kind == Kind::Dict);
  CHECK(integer(*t[5]->find("k"), "") == 3);
  CHECK(t[6]->kind == Kind::Tuple);
  CHECK(t[7]->kind == Kind::Bytes);
  CHECK(t[7]->text == "xy");
}

TEST_CASE("numpy float64 scalars decode in protocols 5 and 2") {
  const Document doc = Document::parse(kSolutionP5, "sol.pkl");
  const auto& record = sequence(*sequence(doc.root(), 1, "root")[0], 2, "record");
  CHECK(number(*record[0], "cost") == 1.5);
  CHECK_THROWS_AS(integer(*record[0], "cost"), DataError);  // a float scalar is not an integer
  const auto& tour = sequence(*record[1], 3, "tour");
  CHECK(integer(*tour[0], "") == 3);
  CHECK(number(Document::parse(kNumpyP2, "p2.pkl").root(), "scalar") == 1.5);
}

TEST_CASE("an OrderedDict keeps its items in order") {
  const Document doc = Document::parse(kOrderedDictP2, "od.pkl");
  const Value& od = doc.root();
  CHECK(od.is_call_of("collections", "OrderedDict"));
  REQUIRE(od.entries.size() == 2);
  CHECK(od.entries[0].first->text == "a");
  CHECK(number(*od.find("a"), "a") == 1.0);
  CHECK(od.find("b")->kind == Kind::List);
  CHECK(od.find("missing") == nullptr);
}

TEST_CASE("protocol 0 text opcodes") {
  const Document doc = Document::parse(kTextP0, "p0.pkl");
  const auto& outer = sequence(doc.root(), 2, "root");
  CHECK(integer(*outer[0], "") == 1);
  CHECK(sequence(*outer[1], 2, "inner").size() == 2);
}

TEST_CASE("the writer's output reads back") {
  Writer w;
  const double xs[3] = {0.1, -2.5, 1e300};
  w.mark().float_list(xs, 3).str("hello").integer(-70000).integer(5).integer(int64_t{1} << 50).boolean(false).none();
  w.global("collections", "OrderedDict").empty_tuple().reduce().mark().str("key").number(2.0).setitems();
  w.tuple();
  const std::string data = w.finish();
  const Document doc = Document::parse(data, "written.pkl");
  const auto& t = sequence(doc.root(), 8, "root");
  const auto& list = sequence(*t[0], 3, "list");
  CHECK(number(*list[1], "") == -2.5);
  CHECK(number(*list[2], "") == 1e300);
  CHECK(t[1]->text == "hello");
  CHECK(integer(*t[2], "") == -70000);
  CHECK(integer(*t[3], "") == 5);
  CHECK(integer(*t[4], "") == (int64_t{1} << 50));
  CHECK(t[5]->kind == Kind::Bool);
  CHECK(t[6]->kind == Kind::None);
  CHECK(number(*t[7]->find("key"), "") == 2.0);
}

TEST_CASE("truncated and corrupt pickles are data errors naming the file and offset") {
  // Every strict prefix of a valid pickle is truncated somewhere.
  for (std::size_t n = 0; n + 1 < kMixedP5.size(); ++n) {
    CHECK_THROWS_AS(Document::parse(kMixedP5.substr(0, n), "cut.pkl"), DataError);
  }
  CHECK_THROWS_WITH(Document::parse(kMixedP5.substr(0, 40), "cut.pkl"), Catch::Contains("cut.pkl: offset"));
  CHECK_THROWS_WITH(Document::parse(std::string("\x80\x05\xff", 3), "bad.pkl"), Catch::Contains("opcode 0xff"));
  CHECK_THROWS_WITH(Document::parse("a.", "under.pkl"), Catch::Contains("stack underflow"));
  CHECK_THROWS_WITH(Document::parse("h\x07.", "memo.pkl"), Catch::Contains("memo entry 7"));
  CHECK_THROWS_WITH(Document::parse("NN.", "two.pkl"), Catch::Contains("2 values left"));
  CHECK_THROWS_WITH(Document::parse(std::string("\x80\x09.", 3), "proto.pkl"), Catch::Contains("protocol 9"));
  CHECK_THROWS_WITH(Document::parse("t.", "mark.pkl"), Catch::Contains("no MARK"));
  CHECK_THROWS_WITH(Document::parse(std::string("X\xff\xff\xff\x7f", 5), "huge.pkl"), Catch::Contains("does not fit"));
}

TEST_CASE("typed access reports what it found instead") {
  const Document doc = Document::parse(kMixedP5, "mixed.pkl");
  const auto& t = sequence(doc.root(), "root");
  CHECK_THROWS_WITH(number(*t[2], "f.pkl: record 0, capacity"),
                    Catch::Contains("f.pkl: record 0, capacity: expected a number, got a str 'ab'"));
  CHECK_THROWS_WITH(sequence(*t[1], 4, "demand"), Catch::Contains("expected 4 entries, got 5"));
  CHECK_THROWS_WITH(sequence(*t[3], "tour"), Catch::Contains("expected a list"));
}

TEST_CASE("self-referencing structures do not hang or leak") {
  // ]q\x00h\x00a. : a list appended to itself (the memo makes cycles possible).
  const Document doc = Document::parse(std::string("]q\x00h\x00" "a.", 7), "cycle.pkl");
  CHECK(doc.root().items.size() == 1);
  CHECK(doc.root().items[0] == &doc.root());
  CHECK(describe(doc.root()) == "a list of 1");
}
