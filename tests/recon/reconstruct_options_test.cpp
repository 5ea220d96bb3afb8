// reconstruct's pipelines and --set keys are declared once (pipelines.h, reconstruct_options.h);
// recon/README.md's tables must be exactly what those tables print, and the parser must apply
// and check what they declare. Oracles: the README text (the user's contract) and the ranges
// written in reconstruct_options.cpp.
#include "aquatof/recon/reconstruct_options.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "aquatof/core/error.h"
#include "aquatof/recon/pipelines.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;
using testing::ReadText;

// The text of recon/README.md between "<!-- BEGIN name -->\n" and "<!-- END name -->".
std::string ReadmeSection(const std::string& name) {
  const std::string text = ReadText(std::filesystem::path(AQUATOF_SOURCE_DIR) / "recon/README.md");
  const std::string begin = "<!-- BEGIN " + name + " -->\n", end = "<!-- END " + name + " -->";
  const std::size_t b = text.find(begin), e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) return "(no section " + name + ")";
  return text.substr(b + begin.size(), e - b - begin.size());
}

TEST(ReconstructOptions, ReadmeKeyTableIsTheRegistrysTable) {
  ReconstructOptions o;
  OptionRegistry r("reconstruct");
  RegisterReconstructOptions(r, &o);
  // On a mismatch, the expected text is printed: paste it into recon/README.md.
  EXPECT_EQ(ReadmeSection("reconstruct-options"), r.MarkdownTable());
}

TEST(ReconstructOptions, ReadmePipelineTableIsThePipelineTable) {
  std::string expected = "| pipeline | calibration | stages |\n|---|---|---|\n";
  for (const PipelineSpec& p : Pipelines())
    expected += "| `" + std::string(p.name) + "` | " + PipelineCalibrationText(p.calibration) +
                " | " + p.description + " |\n";
  EXPECT_EQ(ReadmeSection("pipelines"), expected);
}

TEST(Pipelines, EachNamesTheCalibrationItNeedsAndItsStages) {
  // Oracle: design.md's pipelines (each adds one stage to the one before it; exact and pinhole
  // are the two under-water camera models).
  using C = PipelineCalibration;
  EXPECT_EQ(PipelineNameList(), "raw, calib, median, thesis, exact, pinhole");
  EXPECT_EQ(FindPipeline("magic"), nullptr);
  const auto need = [](const char* n) { return FindPipeline(n)->calibration; };
  EXPECT_EQ(need("raw"), C::kNone);
  for (const char* n : {"calib", "median", "thesis", "pinhole"}) EXPECT_EQ(need(n), C::kPinhole);
  EXPECT_EQ(need("exact"), C::kRefractiveOptional);
  for (const PipelineSpec& p : Pipelines()) {
    const std::string n = p.name;
    EXPECT_EQ(p.median, n != "raw" && n != "calib") << n;
    EXPECT_EQ(p.thesis, n == "thesis") << n;
    EXPECT_EQ(p.pinhole_tof, n == "pinhole") << n;
    EXPECT_EQ(p.refractive, n == "exact") << n;
  }
}

TEST(ReconstructOptions, OverridesAreAppliedAndCheckedAgainstTheRegistry) {
  Housing housing;
  housing.present = true;
  housing.air_gap_m = 0.002;
  housing.thickness_m = 0.003;
  const ReconstructOptions d = ParseReconstructOptions({}, housing);
  EXPECT_DOUBLE_EQ(d.thesis_housing.air_gap_m, 0.002);  // the dataset's, unless set
  const ReconstructOptions o = ParseReconstructOptions(
      {"median.window=7", "median.method=sort", "icp.iterations=[4, 3, 2]", "fusion.track=false",
       "thesis.tof.air_gap_m=0.004", "output.points=true", "frames.stride=2"},
      housing);
  EXPECT_EQ(o.median.window, 7);
  EXPECT_EQ(o.median.method, MedianFilterOptions::Method::kSort);
  EXPECT_EQ(o.fusion.icp.iterations, (std::array<int, 3>{4, 3, 2}));
  EXPECT_FALSE(o.fusion.track);
  EXPECT_DOUBLE_EQ(o.thesis_housing.air_gap_m, 0.004);
  EXPECT_DOUBLE_EQ(o.thesis_housing.thickness_m, 0.003);
  EXPECT_TRUE(o.write_points);
  EXPECT_EQ(o.frame_stride, 2);
  // Each error names the key and the rule the registry declares.
  const auto error = [&](const std::string& s) {
    return ErrorOf([&] { ParseReconstructOptions({s}, housing); });
  };
  for (const auto& [set, words] : std::vector<std::pair<std::string, std::string>>{
           {"median.window=4", "odd, in [3, 15]"},
           {"median.method=mean", "histogram or sort"},
           {"tsdf.resolution=100", "a multiple of 8"},
           {"icp.max_angle_deg=120", "in (0, 90]"},
           {"thesis.tof.air_gap_m=-0.001", ">= 0"},
           {"output.cloud_pixel_stride=0", "in [1, 64]"},
           {"tsdf.resolutio=64", "tsdf.resolutio"}}) {
    const std::string e = error(set);
    EXPECT_NE(e.find(set.substr(0, set.find('='))), std::string::npos) << set << ": " << e;
    EXPECT_NE(e.find(words), std::string::npos) << set << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // A combination the stages refuse: ICP on more levels than the pyramid has.
  EXPECT_NE(ErrorOf([&] {
              ParseReconstructOptions({"pyramid.levels=2", "icp.levels=3"}, housing);
            }).find("icp.levels"),
            std::string::npos);
}

TEST(ReconstructOptions, TheRecordHoldsEveryRegisteredKey) {
  ReconstructOptions o;
  o.median.window = 9;
  const nlohmann::json j = ReconstructOptionsJson(o);
  OptionRegistry r("reconstruct");
  RegisterReconstructOptions(r, &o);
  for (const auto& option : r.options()) {
    std::string pointer = option->key();
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    const nlohmann::json::json_pointer ptr("/" + pointer);
    ASSERT_TRUE(j.contains(ptr)) << option->key();
    EXPECT_EQ(j.at(ptr), option->Value()) << option->key();
  }
  EXPECT_EQ(j["median"]["window"], 9);
}

}  // namespace
}  // namespace aquatof
