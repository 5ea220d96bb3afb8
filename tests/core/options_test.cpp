// The option registry (core/options.h): one table parses --set overrides, checks every value
// against its declared range, records the effective values and documents them. Oracles: the
// ranges and defaults declared in each test (the registry must report exactly those).
#include "aquatof/core/options.h"

#include <gtest/gtest.h>

#include "aquatof/core/error.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;

enum class Shape { kRound, kSquare };

struct Fields {
  int window = 5;
  double distance_m = 0.5;
  bool flag = false;
  Shape shape = Shape::kRound;
  std::array<int, 3> steps = {10, 5, 4};
  std::optional<double> limit;
};

OptionRegistry Registry(Fields* f) {
  OptionRegistry r("test");
  r.Add("filter.window", &f->window).Odd().Min(3).Max(15).Unit("px").Doc("window side");
  r.Add("filter.distance_m", &f->distance_m).Above(0).Unit("m").Doc("a distance");
  r.Add("flag", &f->flag).Doc("a switch");
  r.AddChoice("filter.shape", &f->shape, {{"round", Shape::kRound}, {"square", Shape::kSquare}})
      .Doc("a choice");
  r.Add("steps", &f->steps).Min(0).Max(100).Doc("three counts");
  r.Add("limit", &f->limit).Min(1).Flag("--limit").Doc("optional");
  return r;
}

TEST(OptionRegistry, OverridesSetTheBoundFieldsAndALaterOneWins) {
  Fields f;
  OptionRegistry r = Registry(&f);
  r.ApplyOverrides({"filter.window=7", "filter.shape=square", "steps=[1, 2, 3]", "flag=true",
                    "filter.window=9", "limit=2.5"});
  EXPECT_EQ(f.window, 9);
  EXPECT_EQ(f.shape, Shape::kSquare);
  EXPECT_EQ(f.steps, (std::array<int, 3>{1, 2, 3}));
  EXPECT_TRUE(f.flag);
  EXPECT_EQ(f.limit, 2.5);
  EXPECT_TRUE(r.Given("filter.window"));
  EXPECT_FALSE(r.Given("filter.distance_m"));
  EXPECT_DOUBLE_EQ(f.distance_m, 0.5);
}

TEST(OptionRegistry, ValuesOutsideTheDeclaredRangeNameTheOverrideAndTheRule) {
  const auto error = [](const std::string& override_text) {
    Fields f;
    OptionRegistry r = Registry(&f);
    return ErrorOf([&] { r.ApplyOverrides({override_text}); });
  };
  const std::string even = error("filter.window=4");
  EXPECT_NE(even.find("filter.window"), std::string::npos) << even;
  EXPECT_NE(even.find("must be odd, in [3, 15]"), std::string::npos) << even;
  EXPECT_NE(error("filter.window=17").find("in [3, 15]"), std::string::npos);
  EXPECT_NE(error("filter.distance_m=0").find("> 0"), std::string::npos);
  EXPECT_NE(error("steps=[1, 2, 300]").find("in [0, 100]"), std::string::npos);
  EXPECT_NE(error("filter.shape=oval").find("round or square"), std::string::npos);
  EXPECT_NE(error("filter.window=abc").find("filter.window"), std::string::npos);
  EXPECT_NE(error("filter.windw=5").find("filter.windw"), std::string::npos);
  EXPECT_NE(error("limit=0.5").find(">= 1"), std::string::npos);
  // Values inside the range are accepted.
  EXPECT_EQ(error("filter.window=3"), "no error");
  EXPECT_EQ(error("filter.window=15"), "no error");
}

TEST(OptionRegistry, ValidateChecksFieldsSetByACallerAndNamesTheFlag) {
  Fields f;
  OptionRegistry r = Registry(&f);
  EXPECT_EQ(ErrorOf([&] { r.Validate(); }), "no error");
  f.limit = 0.25;
  r.options().back()->MarkGiven("--limit");
  const std::string e = ErrorOf([&] { r.Validate(); });
  EXPECT_NE(e.find("--limit"), std::string::npos) << e;
  EXPECT_NE(e.find(">= 1"), std::string::npos) << e;
}

TEST(OptionRegistry, RecordsEveryEffectiveValueNestedAtItsDots) {
  Fields f;
  OptionRegistry r = Registry(&f);
  r.ApplyOverrides({"filter.shape=square"});
  const nlohmann::json j = r.ToJson();
  EXPECT_EQ(j["filter"]["window"], 5);
  EXPECT_EQ(j["filter"]["distance_m"], 0.5);
  EXPECT_EQ(j["filter"]["shape"], "square");
  EXPECT_EQ(j["flag"], false);
  EXPECT_EQ(j["steps"], nlohmann::json::array({10, 5, 4}));
  EXPECT_TRUE(j["limit"].is_null());
  EXPECT_EQ(j.size(), 4u);  // filter, flag, steps, limit
}

TEST(OptionRegistry, DocumentsDefaultsRangesAndUnits) {
  Fields f;
  OptionRegistry r = Registry(&f);
  const std::string md = r.MarkdownTable();
  EXPECT_EQ(md.rfind("| option | key | default | allowed | unit | meaning |\n", 0), 0u) << md;
  EXPECT_NE(md.find("|  | `filter.window` | 5 | odd, in [3, 15] | px | window side |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `--limit` | `limit` | unset | >= 1 |  | optional |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("| round, square |"), std::string::npos) << md;
  EXPECT_NE(md.find("| [10, 5, 4] |"), std::string::npos) << md;
  EXPECT_NE(r.HelpText().find("filter.distance_m = 0.5  (> 0, m)"), std::string::npos)
      << r.HelpText();
  EXPECT_THROW(r.Add("flag", &f.flag), std::logic_error);
}

TEST(OptionRegistry, NumbersPrintAsTheShortestExactText) {
  EXPECT_EQ(FormatOptionNumber(0.1), "0.1");
  EXPECT_EQ(FormatOptionNumber(1.3274), "1.3274");
  EXPECT_EQ(FormatOptionNumber(192), "192");
  EXPECT_EQ(FormatOptionNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatOptionNumber(100), "100");
  EXPECT_EQ(FormatOptionNumber(-10), "-10");
  EXPECT_EQ(FormatOptionNumber(0.25), "0.25");
}

}  // namespace
}  // namespace aquatof
