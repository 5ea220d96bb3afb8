// The typed JSON reader: every error is an InputError naming the file and the key path. Oracle:
// the documented messages ("FILE: PATH: expected ..., got TYPE"), and the values read back.
#include "aquatof/core/json_reader.h"

#include <gtest/gtest.h>

#include <string>

#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;

const char* const kDocument = R"({"a": {"b": [1, "x", 2.5], "n": 3, "s": "text", "t": true,
                                     "v": [0.5, -1, 2], "nul": null},
                               "list": [{"k": 1}, {"k": "no"}]})";

TEST(JsonReader, ValuesOfTheRightType) {
  const JsonNode root = JsonNode::Parse(kDocument, "f.json");
  const JsonNode a = root.At("a");
  EXPECT_EQ(a.path(), "a");
  EXPECT_EQ(a.At("n").Integer(), 3);
  EXPECT_EQ(a.Number("n"), 3.0);
  EXPECT_EQ(a.String("s"), "text");
  EXPECT_TRUE(a.Bool("t"));
  EXPECT_EQ(a.At("v").Vector3(), Eigen::Vector3d(0.5, -1, 2));
  EXPECT_EQ(a.Number("missing", 7.0), 7.0);
  EXPECT_EQ(a.String("missing", "d"), "d");
  EXPECT_FALSE(a.Optional("nul").has_value());  // null counts as absent
  EXPECT_FALSE(a.Optional("missing").has_value());
  EXPECT_EQ(root.At("list").Elements()[1].path(), "list.1");
}

TEST(JsonReader, EveryErrorNamesTheFileAndTheKeyPath) {
  const JsonNode root = JsonNode::Parse(kDocument, "f.json");
  const JsonNode a = root.At("a");
  EXPECT_EQ(ErrorOf([&] { a.At("b").Elements()[1].Number(); }),
            "f.json: a.b.1: expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { a.At("b").Vector3(); }), "f.json: a.b.1: expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { a.At("v").Vector2(); }),
            "f.json: a.v: expected a list of 2 numbers, got 3");
  EXPECT_EQ(ErrorOf([&] { a.At("s").Vector3(); }),
            "f.json: a.s: expected a list of 3 numbers, got string");
  EXPECT_EQ(ErrorOf([&] { a.At("zz"); }), "f.json: a.zz: missing");
  EXPECT_EQ(ErrorOf([&] { a.At("s").At("x"); }), "f.json: a.s: expected an object, got string");
  EXPECT_EQ(ErrorOf([&] { a.Number("s", 1.0); }), "f.json: a.s: expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { a.At("b").Elements()[2].Integer(); }),
            "f.json: a.b.2: expected an integer, got number");
  EXPECT_EQ(ErrorOf([&] { a.At("n").String(); }), "f.json: a.n: expected a string, got number");
  EXPECT_EQ(ErrorOf([&] { a.At("n").Bool(); }), "f.json: a.n: expected true or false, got number");
  EXPECT_EQ(ErrorOf([&] { a.At("n").NumberIn(0, 1); }), "f.json: a.n: is 3, allowed [0, 1]");
  EXPECT_EQ(ErrorOf([&] { root.At("list").Elements()[0].String("k"); }),
            "f.json: list.0.k: expected a string, got number");
  EXPECT_EQ(ErrorOf([&] { root.At("list").Elements()[1].Number("k"); }),
            "f.json: list.1.k: expected a number, got string");
  EXPECT_EQ(ErrorOf([&] {
              a.RequireKnownKeys({"b", "n", "s", "t", "v"});
            }),
            "f.json: a.nul: unknown key");
  EXPECT_EQ(ErrorOf([&] { a.FailAt("b", "custom"); }), "f.json: a.b: custom");
}

TEST(JsonReader, MalformedTextNamesTheFile) {
  const std::string e = ErrorOf([] { JsonNode::Parse("{\"a\": ", "g.json"); });
  EXPECT_EQ(e.rfind("g.json: malformed JSON: ", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

// Oracle: RFC 8259 numbers have no range, nlohmann's parser throws out_of_range (not parse_error)
// for one beyond double's: that too is malformed input, not a failure of the program. Found by
// fuzz/calib_json_fuzz.cpp (tests/core/data/fuzz/calib_number_overflow.json).
TEST(JsonReader, ANumberBeyondDoublesRangeIsMalformed) {
  const std::string e = ErrorOf([] { JsonNode::Parse("{\"a\": 1e999}", "h.json"); });
  EXPECT_EQ(e.rfind("h.json: malformed JSON: ", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST(JsonReader, AMissingFileIsBadInput) {
  const testing::TempDir tmp;
  const std::string e = ErrorOf([&] { JsonNode::Load(tmp.path() / "none.json"); });
  EXPECT_NE(e.find("none.json"), std::string::npos) << e;
}

}  // namespace
}  // namespace aquatof
