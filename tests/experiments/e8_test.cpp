// Experiment E8 at test size: the shipped experiments/e8_calibration_distance.yaml with its grid
// cut to the 2 mm housing with the port square, one calibration distance (0.5 m) and three walls
// (0.40, 0.50, 0.65 m), plus one cell with a 30 mm air gap (wall 0.50 m), run cell by cell by
// RunCell. Oracles: synthetic ground truth (the wall plane z = D, the EXR's
// true points, the scene's housing) and closed-form physics, with tolerances from the only noise
// injected (noise off: the depth PNG's 1 mm quantisation of the reported Z):
//  - a flat port magnifies paraxial rays by n_water / n_air: the under-water pinhole's focal length
//    is the in-air one times the water's phase index (air-relative, media.h's at 850 nm, 20 C);
//  - a model without error puts the wall within half a quantisation step: a 1 mm step of reported
//    Z is at most (cos th_w / cos th_a) / n_g = 0.82 mm of depth in water (image corner), so the
//    mean distance of the exact and pinhole meshes to the wall stays below 0.41 mm;
//  - the pinhole, its ToF made exact, differs from the refractive model by at most what a camera
//    with one centre of projection cannot represent: the largest distance of a water ray from the
//    centre plus the largest error of taking the housing's path on the axis, computed here from
//    core's traces; at every distance, the calibration distance included or not;
//  - the pinhole's centre of projection is the flat port's virtual centre (0.3-0.4 mm behind the
//    camera's): its reprojection error of true points falls as 1 / D (RMS x D constant);
//  - the thesis's ToF correction uses the phase index 1.33 for the group index 1.341, which puts
//    the wall 0.84 % of the distance too far: 2.1 mm more at 0.65 m than at 0.40 m; its Algorithm
//    1 errs the other way by 1.4-2.1 mm, not growing with the distance (experiments/README.md,
//    E8), so at least half of the 2.1 mm must show;
//  - the air gap: the Ceres calibration finds a 30 mm gap from its 1 mm start; the pinhole stays
//    within that housing's single-viewpoint bound of the refractive model, and its reprojection
//    error grows with the water rays' offset from one centre (core's traces at 2 and 30 mm).
// And the documented summary.csv columns calib_fx_ratio, reprojection_rms_px
// (experiments/README.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/port.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/experiments/sweep.h"
#include "common/housing_util.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using Json = nlohmann::json;

TEST(E8, PinholeMatchesItsFocalLengthAndTheRefractiveModelWhileTheThesisToFDrifts) {
  testing::TempDir tmp;
  const std::filesystem::path file =
      std::filesystem::path(AQUATOF_SOURCE_DIR) / "experiments" / "e8_calibration_distance.yaml";
  const Experiment e = LoadExperiment(
      file, {"grid.0.values=[{air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}, "
             "tilt_deg: [0, 0]}]",
             "grid.0.labels=[gap 2 mm]", "grid.1.values=[0.5]", "grid.1.labels=[0.50]",
             "grid.2.values=[[0, 0, 0.40], [0, 0, 0.50], [0, 0, 0.65]]",
             "grid.2.labels=[0.40, 0.50, 0.65]"});
  ASSERT_EQ(e.num_cells(), 3u);
  const double distances[3] = {0.40, 0.50, 0.65};
  std::map<std::string, double> mae[3];
  double reprojection_rms_px[3] = {0, 0, 0};
  double fx_ratio[3] = {0, 0, 0};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(e.CellCalibrationDistance(i), 0.5);
    RunCell(e, i, tmp.path());
    const Json cell = Json::parse(testing::ReadText(CellDir(tmp.path(), i) / "cell.json"));
    const Json& c = cell.at("calibration");
    // The paraxial magnification of the port (the fits over the field with k1..k3 land within
    // 2e-4 of it for calibration distances of 0.4 to 0.6 m).
    EXPECT_NEAR(c.at("pinhole").at("fx_ratio").get<double>(),
                testing::WaterHousing().outside.n_phase, 2e-3);
    EXPECT_NEAR(c.at("pinhole").at("fy_ratio").get<double>(),
                testing::WaterHousing().outside.n_phase, 2e-3);
    // The Ceres calibration from exact corners is the scene's housing (its reprojection of the
    // true points is limited by their float storage in the EXR).
    EXPECT_LT(std::abs(c.at("refractive").at("air_gap_error_m").get<double>()), 1e-6);
    EXPECT_LT(c.at("refractive").at("normal_error_deg").get<double>(), 1e-4);
    EXPECT_LT(c.at("refractive").at("reprojection").at("rms_px").get<double>(), 1e-3);
    reprojection_rms_px[i] = c.at("pinhole").at("reprojection").at("rms_px").get<double>();
    fx_ratio[i] = c.at("pinhole").at("fx_ratio").get<double>();
    for (const char* p : {"thesis", "pinhole", "exact"})
      mae[i][p] = cell.at("pipelines").at(p).at("score").at("mean_abs_m").get<double>();
    std::printf(
        "E8 wall %.2f m: mean |distance| thesis %.3f, pinhole %.3f, exact %.3f mm; "
        "pinhole reprojection %.3f px\n",
        distances[i], 1e3 * mae[i]["thesis"], 1e3 * mae[i]["pinhole"], 1e3 * mae[i]["exact"],
        reprojection_rms_px[i]);
  }

  // What a single centre of projection cannot represent, from the scene's camera and a housing
  // with the given air gap: the largest distance of a water ray from the centre, and the largest
  // error of taking the housing's path on the axis.
  const Housing h = testing::WaterHousing();  // the default housing's port and water
  auto single_viewpoint = [&](double air_gap_m, double* max_offset_m, double* max_housing_path_m) {
    Housing with_gap = h;
    with_gap.air_gap_m = air_gap_m;
    const FlatPort port(with_gap);
    const RefractiveCamera camera(Intrinsics::KinectV2(), port);
    const FlatPort::Trace axial = port.TraceFromCamera(Eigen::Vector3d::UnitZ());
    *max_offset_m = *max_housing_path_m = 0;
    for (int v = 0; v < camera.height(); v += 4)
      for (int u = 0; u < camera.width(); u += 4) {
        const FlatPort::Trace& t = camera.Pixel(u, v).trace;
        if (t.status != RayStatus::kOk) continue;
        const Eigen::Vector3d& x = t.exit_point;
        const Eigen::Vector3d& d = t.direction_out;
        *max_offset_m = std::max(*max_offset_m, (x - x.dot(d) * d).norm());
        const double error =
            (axial.exit_point.norm() - axial.group_path_to_exit_m / h.outside.n_group) -
            (x.norm() - t.group_path_to_exit_m / h.outside.n_group);
        *max_housing_path_m = std::max(*max_housing_path_m, std::abs(error));
      }
    return *max_offset_m + *max_housing_path_m;
  };
  double max_offset_m = 0, max_housing_path_m = 0;
  const double single_viewpoint_bound_m =
      single_viewpoint(h.air_gap_m, &max_offset_m, &max_housing_path_m);
  std::printf("single-viewpoint bound %.3f mm (ray offset %.3f, housing path %.3f)\n",
              1e3 * single_viewpoint_bound_m, 1e3 * max_offset_m, 1e3 * max_housing_path_m);
  ASSERT_GT(single_viewpoint_bound_m, 0.0);
  ASSERT_LT(single_viewpoint_bound_m, 1e-3);  // a few-mm housing is nearly one viewpoint

  const double half_step_m = 0.5 * 0.82e-3;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(mae[i]["exact"], half_step_m) << distances[i];
    EXPECT_LT(mae[i]["pinhole"], half_step_m) << distances[i];
    EXPECT_LT(std::abs(mae[i]["pinhole"] - mae[i]["exact"]), single_viewpoint_bound_m)
        << distances[i];
    EXPECT_GT(mae[i]["thesis"], mae[i]["exact"] + 1e-3) << distances[i];
    // A fixed offset of the centre of projection: an angular error falling as 1 / D.
    EXPECT_NEAR(reprojection_rms_px[i] * distances[i] / (reprojection_rms_px[1] * distances[1]),
                1.0, 0.1)
        << distances[i];
  }
  // summary.csv carries the calibration columns (no source tree: no figures drawn).
  Collect(e, tmp.path(), {});
  const std::string csv = testing::ReadText(tmp.path() / "summary.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find(",tracked,resets,calib_fx_ratio,reprojection_rms_px"), std::string::npos)
      << header;
  char pinhole_row_end[64];
  std::snprintf(pinhole_row_end, sizeof pinhole_row_end, ",%.6g,%.6g\n", fx_ratio[0],
                reprojection_rms_px[0]);
  EXPECT_NE(csv.find(pinhole_row_end), std::string::npos) << pinhole_row_end << csv;

  // The air gap (experiments/README.md, E8): one cell of the shipped experiment with a 30 mm gap
  // (its window grown with the gap, as in the experiment), calibrated at 0.5 m, wall at 0.50 m.
  const Experiment e30 = LoadExperiment(
      file, {"grid.0.values=[{air_gap_m: 0.030, port: {material: pmma, thickness_m: 0.003}, "
             "tilt_deg: [0, 0], window_m: [0.0975, 0.0825]}]",
             "grid.0.labels=[gap 30 mm]", "grid.1.values=[0.5]", "grid.1.labels=[0.50]",
             "grid.2.values=[[0, 0, 0.50]]", "grid.2.labels=[0.50]"});
  ASSERT_EQ(e30.num_cells(), 1u);
  const std::filesystem::path dir30 = tmp.path() / "gap30";
  RunCell(e30, 0, dir30);
  const Json cell30 = Json::parse(testing::ReadText(CellDir(dir30, 0) / "cell.json"));
  const Json& c30 = cell30.at("calibration");
  std::map<std::string, double> mae30;
  for (const char* p : {"pinhole", "exact"})
    mae30[p] = cell30.at("pipelines").at(p).at("score").at("mean_abs_m").get<double>();
  const double reprojection30_px = c30.at("pinhole").at("reprojection").at("rms_px").get<double>();
  double max_offset30_m = 0, max_housing_path30_m = 0;
  const double bound30_m = single_viewpoint(0.030, &max_offset30_m, &max_housing_path30_m);
  std::printf(
      "E8 gap 30 mm, wall 0.50 m: mean |distance| pinhole %.3f, exact %.3f mm; pinhole "
      "reprojection %.3f px (2 mm: %.3f); single-viewpoint bound %.3f mm (ray offset %.3f, "
      "housing path %.3f)\n",
      1e3 * mae30["pinhole"], 1e3 * mae30["exact"], reprojection30_px, reprojection_rms_px[1],
      1e3 * bound30_m, 1e3 * max_offset30_m, 1e3 * max_housing_path30_m);
  // The Ceres calibration finds the 30 mm gap from its untilted 1 mm start (synthetic truth).
  EXPECT_LT(std::abs(c30.at("refractive").at("air_gap_error_m").get<double>()), 1e-6);
  EXPECT_LT(c30.at("refractive").at("normal_error_deg").get<double>(), 1e-4);
  // The refractive model does not care about the gap; the pinhole stays within what one centre
  // of projection cannot represent for this housing.
  EXPECT_LT(mae30["exact"], half_step_m);
  EXPECT_LT(std::abs(mae30["pinhole"] - mae30["exact"]), bound30_m);
  // The gap effect, to first order: a central model sees a water ray that misses its centre by
  // an offset d at an angle of d / D, so its reprojection error of the wall's true points scales
  // with the rays' offset from one centre (the 1 / D law above is the same at a fixed gap). From
  // 2 to 30 mm the largest offset grows 22.5-fold; the fit redistributes the error over the
  // field (focal length, distortion, board poses), so allow a third either way (the shipped
  // experiment's ratios over the calibration distances, 0.4-0.6 m: 21-25). No gap effect
  // (ratio 1) fails.
  const double offset_ratio = max_offset30_m / max_offset_m;
  const double reprojection_ratio = reprojection30_px / reprojection_rms_px[1];
  std::printf("gap 30 / 2 mm: ray offset x%.1f, pinhole reprojection x%.1f\n", offset_ratio,
              reprojection_ratio);
  EXPECT_GT(offset_ratio, 10.0);
  EXPECT_GT(reprojection_ratio, offset_ratio / 1.4);
  EXPECT_LT(reprojection_ratio, 1.4 * offset_ratio);

  EXPECT_GT(mae[1]["thesis"], mae[0]["thesis"]);
  EXPECT_GT(mae[2]["thesis"], mae[1]["thesis"]);
  EXPECT_GT(mae[2]["thesis"] - mae[0]["thesis"],
            0.5 * (h.outside.n_group / kThesisIndices.water - 1.0) * 0.25);
}

}  // namespace
}  // namespace aquatof
