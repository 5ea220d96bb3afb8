// The shipped experiment files (experiments/*.yaml) run at small size through `aquatof sweep`,
// with their claims asserted on the documented summary.csv (experiments/README.md).
//
// E6 (turbidity x port thickness): the experiment itself, cut down with --set to one port, four
// turbidities, three frames, the exact pipeline and a 128^3 volume. Oracle: single-scattering
// physics (physics.md section 5). The wall's return falls as exp(-2 b d) while the backscatter
// return grows with b, so (i) the fraction of valid pixels falls strictly with b, (ii) the
// completeness of the wall in view falls with it, and (iii) while the centre stays valid, the
// phasor mixture pulls its reported depth toward the camera. The margins are far above the
// sampling noise of the injected sensor noise: a valid fraction over 3 x 512 x 424 pixels has a
// binomial standard deviation below 0.002, and the centre patch's temporal depth noise is
// ~6-9 mm per pixel, averaged over a 21 x 21 patch (< 1 mm).
#include <gtest/gtest.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

using testing::CsvNumber;

TEST(ShippedExperiments, E6ValidFractionAndCompletenessFallWithTurbidity) {
  testing::TempDir dir;
  const fs::path e6 = fs::path(AQUATOF_SOURCE_DIR) / "experiments" / "e6_turbidity_thickness.yaml";
  const std::vector<double> b = {0.0, 0.25, 0.5, 1.0};
  const testing::CommandResult r = testing::RunAquatof(
      "sweep '" + e6.string() + "' --out '" + (dir.path() / "e6").string() +
          "' --jobs 2 --set render.frames=3 --set 'grid.0.values=[0.0,0.25,0.5,1.0]'"
          " --set 'grid.1.values=[0.003]' --set 'grid.1.labels=[3]'"
          " --set 'measure.reconstruct.pipelines=[exact]'"
          " --set 'measure.reconstruct.set=[tsdf.resolution=128,tsdf.voxels_per_m=256]'"
          " --set 'plots=[]'",
      dir.path() / "logs");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::ReadCsvRows(dir.path() / "e6" / "summary.csv");
  ASSERT_EQ(rows.size(), b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_NEAR(CsvNumber(rows[i], "scattering_per_m"), b[i], 1e-12) << "cell order";
  }

  // Clear water: the whole wall is valid and the exact pipeline is accurate (recon's own bound
  // for the pool wall is 1.5 mm).
  EXPECT_GT(CsvNumber(rows[0], "valid_fraction"), 0.95);
  EXPECT_GT(CsvNumber(rows[0], "completeness_observed"), 0.95);
  EXPECT_LT(CsvNumber(rows[0], "mean_abs_m"), 0.0015);

  for (std::size_t i = 1; i < b.size(); ++i) {
    SCOPED_TRACE("b = " + std::to_string(b[i]) + " /m");
    EXPECT_LT(CsvNumber(rows[i], "valid_fraction"),
              CsvNumber(rows[i - 1], "valid_fraction") - 0.01);
    EXPECT_LE(CsvNumber(rows[i], "completeness_observed"),
              CsvNumber(rows[i - 1], "completeness_observed"));
    if (CsvNumber(rows[i], "centre_valid_fraction") > 0.5) {
      EXPECT_LT(CsvNumber(rows[i], "centre_reported_z_m"),
                CsvNumber(rows[i - 1], "centre_reported_z_m") - 0.005);
    }
    // Any turbidity costs accuracy: backscatter biases the depth toward the camera.
    EXPECT_GT(CsvNumber(rows[i], "mean_abs_m"), CsvNumber(rows[0], "mean_abs_m"));
  }
  // The strongest turbidity here leaves (almost) nothing of the wall.
  EXPECT_LT(CsvNumber(rows.back(), "valid_fraction"), 0.2);
  EXPECT_LT(CsvNumber(rows.back(), "completeness_observed"), 0.05);
}

}  // namespace
}  // namespace aquatof
