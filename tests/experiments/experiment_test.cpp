// Unit tests of the experiment file (experiments/README.md): the grid's cell order, the cells'
// overrides and seeds, and strict parsing. Oracles: the documented row-major order (last axis
// fastest), the documented seed range of render.seed, and the file:line:key error contract.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "aquatof/experiments/sweep.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;
using testing::WriteText;

class ExperimentFile : public ::testing::Test {
 protected:
  // A scene with one object, so that grid axes can set its keys.
  void SetUp() override {
    WriteText(dir() / "scene.yaml",
              "format: aquatof-scene/1\n"
              "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, 0.5]}\n");
  }
  std::filesystem::path Write(const std::string& text) {
    WriteText(dir() / "e.yaml", text);
    return dir() / "e.yaml";
  }
  const std::filesystem::path& dir() const { return temp_.path(); }

 private:
  testing::TempDir temp_;
};

constexpr const char* kTwoAxes =
    "format: aquatof-experiment/1\n"
    "name: two_axes\n"
    "scene: scene.yaml\n"
    "seed: 11\n"
    "set: [medium.salinity_psu=35]\n"
    "grid:\n"
    "  - {key: medium.scattering_per_m, name: b, values: [0, 0.5, 1]}\n"
    "  - {key: housing.port.thickness_m, name: t, values: [0.002, 0.005], labels: [2, 5]}\n";

TEST_F(ExperimentFile, CellsAreTheGridProductLastAxisFastest) {
  const Experiment e = LoadExperiment(Write(kTwoAxes), {});
  ASSERT_EQ(e.num_cells(), 6u);
  // Cell 3 = (b index 1, t index 1).
  const auto params = e.CellParameters(3);
  ASSERT_EQ(params.size(), 2u);
  EXPECT_EQ(params[0], (std::pair<std::string, std::string>("b", "0.5")));
  EXPECT_EQ(params[1], (std::pair<std::string, std::string>("t", "5")));
  const auto o = e.CellOverrides(3);
  ASSERT_EQ(o.size(), 4u);  // the common set, two axes, the seed
  EXPECT_EQ(o[0], "medium.salinity_psu=35");
  EXPECT_EQ(o[1], "medium.scattering_per_m=0.5");
  EXPECT_EQ(o[2], "housing.port.thickness_m=0.005");
  EXPECT_EQ(o[3], "render.seed=" + std::to_string(e.CellSeed(3)));
}

TEST_F(ExperimentFile, CellSeedsAreDistinctDeterministicAndValid) {
  const Experiment e = LoadExperiment(Write(kTwoAxes), {});
  std::set<std::uint64_t> seeds;
  for (std::size_t i = 0; i < e.num_cells(); ++i) {
    seeds.insert(e.CellSeed(i));
    EXPECT_LT(e.CellSeed(i), 1000000000u);  // render.seed's range (scenes/README.md)
    EXPECT_EQ(e.CellSeed(i), LoadExperiment(dir() / "e.yaml", {}).CellSeed(i));
  }
  EXPECT_EQ(seeds.size(), e.num_cells());
  const Experiment other = LoadExperiment(dir() / "e.yaml", {"seed=12"});
  EXPECT_NE(other.CellSeed(0), e.CellSeed(0));
}

TEST_F(ExperimentFile, ListValuesReachTheSceneAsYamlFlow) {
  const Experiment e = LoadExperiment(
      Write("format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n"
            "grid:\n  - key: objects.0.pose.translation_m\n    values: [[0, 0, 0.5]]\n"),
      {});
  EXPECT_EQ(e.CellOverrides(0)[0], "objects.0.pose.translation_m=[0, 0, 0.5]");
  EXPECT_EQ(e.CellParameters(0)[0].first, "objects.0.pose.translation_m");  // name defaults
}

// The calibration distance as a grid axis (E8): it reaches the cell's calibration, not the scene.
TEST_F(ExperimentFile, CalibrationDistanceAxisVariesTheCalibrationNotTheScene) {
  const std::string base =
      "format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n"
      "measure: {reconstruct: {pipelines: [pinhole], pinhole_calibration_distance_m: 0.45}}\n";
  const Experiment e = LoadExperiment(
      Write(base +
            "grid:\n  - {key: measure.reconstruct.pinhole_calibration_distance_m, name: cal,\n"
            "     values: [0.4, 0.6]}\n  - {key: medium.scattering_per_m, values: [0, 1]}\n"),
      {});
  ASSERT_EQ(e.num_cells(), 4u);
  EXPECT_DOUBLE_EQ(e.CellCalibrationDistance(0), 0.4);
  EXPECT_DOUBLE_EQ(e.CellCalibrationDistance(3), 0.6);
  const auto o = e.CellOverrides(3);
  ASSERT_EQ(o.size(), 2u);  // the scene axis and the seed only
  EXPECT_EQ(o[0], "medium.scattering_per_m=1");
  EXPECT_EQ(e.CellParameters(3)[0], (std::pair<std::string, std::string>("cal", "0.6")));
  // Without the axis, the experiment's distance.
  EXPECT_DOUBLE_EQ(LoadExperiment(Write(base), {}).CellCalibrationDistance(0), 0.45);
  // Other measurement keys cannot be grid axes; distances are checked.
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Write(base + "grid:\n  - {key: measure.patch_px, values: [3]}\n"), {});
            }).find("e.yaml:6: grid.0.key"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf([&] {
        LoadExperiment(
            Write(base + "grid:\n  - {key: measure.reconstruct.pinhole_calibration_distance_m,\n"
                         "     values: [0.5, 9]}\n"),
            {});
      }).find("grid.0.values.1: expected a distance in [0.1, 5] m"),
      std::string::npos);
}

TEST_F(ExperimentFile, StrictParsingNamesFileLineAndKey) {
  const std::string base = "format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n";
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Write(base + "sede: 3\n"), {});
            }).find("e.yaml:4: sede: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Write(base + "measure: {score: {align: best}}\n"), {});
            }).find("measure.score.align"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(
                  Write("format: aquatof-experiment/1\nname: 'a b'\nscene: scene.yaml\n"), {});
            }).find("e.yaml:2: name"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Write("format: aquatof-experiment/1\nname: x\nscene: missing.yaml\n"),
                             {});
            }).find("scene file not found"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              LoadExperiment(Write(base + "grid:\n  - {key: a, values: [1, 2], labels: [one]}\n"),
                             {});
            }).find("one label per value"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadExperiment(dir() / "none.yaml", {}); }).find("not found"),
            std::string::npos);
}

// Oracle: experiments/README.md's contract: a grid key or value the scene or the reconstruction
// refuses is exit 2 before any cell, naming the experiment file, the value's line and the key.
TEST_F(ExperimentFile, GridKeysAndValuesAreCheckedAgainstTheSceneAndTheReconstruction) {
  const std::string base =
      "format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n"
      "measure: {reconstruct: {pipelines: [exact]}}\ngrid:\n";
  const auto error = [&](const std::string& grid) {
    return ErrorOf([&] { LoadExperiment(Write(base + grid), {}); });
  };
  // A typo in a scene key (line 7: the value's line).
  const std::string typo = error("  - key: medium.scatering_per_m\n    values: [0, 0.5]\n");
  EXPECT_NE(typo.find("e.yaml:7: medium.scatering_per_m: unknown key"), std::string::npos) << typo;
  // A value outside the scene's range (the thickness in millimetres), on its own line.
  const std::string mm = error(
      "  - key: housing.port.thickness_m\n    values:\n      - 0.003\n      - 5\n"
      "    recon_keys: [thesis.tof.perspex_thickness_m]\n");
  EXPECT_NE(mm.find("e.yaml:9: housing.port.thickness_m: value 5 must be in [0, 0.2]"),
            std::string::npos)
      << mm;
  EXPECT_NE(mm.find("grid value 5"), std::string::npos) << mm;
  // A reconstruction key the registry does not know, and a value it refuses.
  const std::string rk = error(
      "  - key: medium.scattering_per_m\n    values: [0, 0.5]\n"
      "    recon_keys: [median.windw]\n");
  EXPECT_NE(rk.find("e.yaml:7: median.windw: unknown key"), std::string::npos) << rk;
  const std::string rv =
      error("  - key: medium.temperature_c\n    values: [5, 4]\n    recon_keys: [median.window]\n");
  EXPECT_NE(rv.find("e.yaml:7: median.window: value 4 must be odd"), std::string::npos) << rv;
  // measure.reconstruct.set and the common set are checked too, at their own lines.
  const std::string rs = ErrorOf([&] {
    LoadExperiment(Write("format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n"
                         "measure:\n  reconstruct:\n    pipelines: [exact]\n"
                         "    set: [tsdf.resolution=100]\n"),
                   {});
  });
  EXPECT_NE(rs.find("e.yaml:7: tsdf.resolution: value 100 must be a multiple of 8"),
            std::string::npos)
      << rs;
  const std::string ss = ErrorOf([&] {
    LoadExperiment(Write("format: aquatof-experiment/1\nname: x\nscene: scene.yaml\n"
                         "set:\n  - medium.salinity=35\n"),
                   {});
  });
  EXPECT_NE(ss.find("e.yaml:5: medium.salinity: unknown key"), std::string::npos) << ss;
  // Valid grids load.
  EXPECT_EQ(error("  - key: housing.port.thickness_m\n    values: [0.002, 0.005]\n"
                  "    recon_keys: [thesis.tof.perspex_thickness_m]\n"),
            "no error");
}

}  // namespace
}  // namespace aquatof
