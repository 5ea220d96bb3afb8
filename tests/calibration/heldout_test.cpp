// Honest uncertainty on housings the calibrator was never tuned on: rendered boards (noise on,
// the renderer's default 4 samples per pixel) under water through housings spanning the
// supported range (air gap 2-30 mm, port tilt up to 5 deg, port 3-10 mm, water 5-30 C) and one
// in-air set of the bare camera, calibrated jointly with the ToF ranges (the joint problem of
// refractive.h: intrinsics shared, the housing and a pose per view). Oracle: the rendered truth
// and the calibrator's own covariance: |error| / std <= 3 for the air gap, the port normal
// (angle / normal std) and fx on every case. A case outside 3 sigma fails the test; the z-scores
// are printed (the full table of more cases: tests/experiments/calibration/heldout.py,
// calibration/README.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "aquatof/calibration/detection.h"
#include "aquatof/calibration/pinhole.h"
#include "aquatof/calibration/refractive.h"
#include "calibration/calibration_test_util.h"

namespace aquatof {
namespace {

struct DetectedSet {
  std::vector<BoardView> views;
  std::vector<std::vector<DepthSample>> depth;
};

DetectedSet RenderAndDetect(const testing::BoardSceneOptions& o, const std::vector<Rigid3>& poses,
                            const char* prefix) {
  const testing::BoardRenderer r = testing::MakeBoardRenderer(o);
  const BoardSpec board;
  DetectedSet set;
  for (std::size_t v = 0; v < poses.size(); ++v) {
    const RenderedFrame f = r.Render(static_cast<int>(v), poses[v]);
    const ImageU16 amplitude = testing::AmplitudeImage(f);
    const BoardDetection d = DetectBoard(amplitude, board, DetectionOptions{});
    if (!d.found) continue;
    set.views.push_back({prefix + std::to_string(v), board.InnerCorners(), d.corners_px});
    if (o.housing)
      set.depth.push_back(BoardDepthSamples(testing::DepthImage(f), 1000.0, amplitude, d.corners_px,
                                            board.inner_x(), board.inner_y(), 4));
  }
  return set;
}

struct HeldOutCase {
  double air_gap_mm, tilt_x_deg, tilt_y_deg, port_mm, temperature_c;
};

TEST(HeldOutHousings, ErrorsWithinThreeReportedSigmas) {
  // The bare camera in air: 12 views at 0.45-0.7 m.
  testing::BoardSceneOptions air_scene;
  air_scene.water = false;
  air_scene.housing = false;
  air_scene.seed = 101;
  const RefractiveCamera air_camera(Intrinsics::KinectV2(), FlatPort(Housing{}));
  const DetectedSet air =
      RenderAndDetect(air_scene, testing::BoardPoses(air_camera, 12, 0.45, 0.7), "air/");
  ASSERT_GE(air.views.size(), 10u);
  const Intrinsics start = CalibratePinhole(air.views, 512, 424, {}).intrinsics;

  const HeldOutCase cases[] = {
      {3.5, 3.0, -2.5, 8.0, 8.0}, {24.0, -1.0, 4.0, 5.0, 27.0}, {11.0, 4.2, 2.0, 3.5, 16.0}};
  int seed = 200;
  for (const HeldOutCase& c : cases) {
    testing::BoardSceneOptions o;
    o.air_gap_m = 1e-3 * c.air_gap_mm;
    o.tilt_x_deg = c.tilt_x_deg;
    o.tilt_y_deg = c.tilt_y_deg;
    o.port_thickness_m = 1e-3 * c.port_mm;
    o.temperature_c = c.temperature_c;
    o.unlimited_window = true;
    o.seed = static_cast<std::uint64_t>(++seed);
    const testing::BoardRenderer r = testing::MakeBoardRenderer(o);
    const RefractiveCamera& truth = r.camera();
    const DetectedSet water = RenderAndDetect(o, testing::BoardPoses(truth, 12, 0.42, 0.58), "");
    ASSERT_GE(water.views.size(), 10u);

    RefractiveCalibrationInput in;
    in.views = water.views;
    in.depth = water.depth;
    in.air_views = air.views;
    in.air_intrinsics = start;
    in.nominal = truth.port().options();  // its air gap and tilt are not read
    const RefractiveCalibrationResult res = CalibrateRefractive(in, {});
    ASSERT_TRUE(res.converged) << res.solver_report;
    ASSERT_TRUE(res.covariance_ok);
    const Housing& h = *res.calibration.housing;
    const std::map<std::string, double> sd = CalibrationStd(res.calibration);
    const double z_gap = (h.air_gap_m - o.air_gap_m) / sd.at("air_gap_m");
    const double normal_deg = testing::AngleDeg(PortNormal(h.tilt_rad), truth.port().normal());
    const double z_normal = normal_deg / sd.at("normal_deg");
    const double z_fx = (res.calibration.intrinsics.fx_px - truth.intrinsics().fx_px) / sd.at("fx");
    std::printf(
        "gap %4.1f mm, tilt [%4.1f, %4.1f] deg, port %3.1f mm, %4.1f C: air gap %+.3f mm (std "
        "%.3f, z %+.2f), normal %.4f deg (std %.4f, z %.2f), fx %+.3f px (std %.3f, z %+.2f), "
        "RMS %.3f px\n",
        c.air_gap_mm, c.tilt_x_deg, c.tilt_y_deg, c.port_mm, c.temperature_c,
        1e3 * (h.air_gap_m - o.air_gap_m), 1e3 * sd.at("air_gap_m"), z_gap, normal_deg,
        sd.at("normal_deg"), z_normal, res.calibration.intrinsics.fx_px - truth.intrinsics().fx_px,
        sd.at("fx"), z_fx, res.calibration.rms_px);
    EXPECT_LE(std::abs(z_gap), 3.0);
    EXPECT_LE(z_normal, 3.0);
    EXPECT_LE(std::abs(z_fx), 3.0);
  }
}

}  // namespace
}  // namespace aquatof
