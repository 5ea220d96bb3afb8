// The refractive calibrator on rendered IR board images under water (detection included),
// image-only and depth-aided, against the housing the images were rendered with. Reduced sets
// (10 views; calibration_bench runs 30): the image-only port normal is observable only through
// the centre of the refraction pattern, so its precision is set by the view count and the corner
// noise, and the oracle for it is the calibrator's own covariance (3 sigma) checked for
// consistency with the truth; the other tolerances are the calibrator's targets (noise-free: RMS <
// 0.05 px, depth-aided air gap < 0.2 mm; default noise: RMS within 1.5 x the corner error actually
// present, depth-aided air gap < 0.5 mm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "aquatof/calibration/detection.h"
#include "aquatof/calibration/refractive.h"
#include "aquatof/core/dataset.h"
#include "calibration/calibration_test_util.h"

namespace aquatof {
namespace {

struct RenderedSet {
  RefractiveCalibrationInput input;  // with depth samples
  Housing true_port;
  double corner_error_rms_px = 0;  // detected vs true
  Eigen::Vector3d true_normal;
  double true_air_gap_m = 0;
};

// `count` views of the board under water through the default housing tilted (1.5, -0.8) deg.
std::unique_ptr<RenderedSet> RenderSet(int count, int spp, bool noise) {
  auto set = std::make_unique<RenderedSet>();
  testing::BoardSceneOptions o;
  o.samples_per_pixel = spp;
  o.noise = noise;
  const testing::BoardRenderer r = testing::MakeBoardRenderer(o);
  const RefractiveCamera& camera = r.camera();
  const std::vector<Rigid3> poses = testing::BoardPoses(camera, count, 0.42, 0.58);
  const BoardSpec board;
  double ss = 0;
  int n = 0;
  for (int v = 0; v < count; ++v) {
    const RenderedFrame f = r.Render(v, poses[static_cast<std::size_t>(v)]);
    const ImageU16 amplitude = testing::AmplitudeImage(f);
    const BoardDetection d = DetectBoard(amplitude, board, DetectionOptions{});
    EXPECT_TRUE(d.found) << "view " << v << ": " << d.message;
    if (!d.found) continue;
    BoardView view;
    view.name = std::to_string(v);
    view.object_points = board.InnerCorners();
    view.image_points = d.corners_px;
    for (std::size_t i = 0; i < view.object_points.size(); ++i) {
      const Eigen::Vector2d truth =
          camera.Project(poses[static_cast<std::size_t>(v)] * view.object_points[i]).pixel;
      ss += (d.corners_px[i] - truth).squaredNorm();
      ++n;
    }
    set->input.views.push_back(view);
    set->input.depth.push_back(BoardDepthSamples(testing::DepthImage(f), 1000.0, amplitude,
                                                 d.corners_px, board.inner_x(), board.inner_y(),
                                                 4));
  }
  set->corner_error_rms_px = std::sqrt(ss / std::max(n, 1));
  const Housing& po = camera.port().options();
  set->input.air_intrinsics = camera.intrinsics();
  set->input.nominal = po;  // its air gap and tilt are not read: the fit starts from the options
  set->true_normal = camera.port().normal();
  set->true_port = po;
  set->true_air_gap_m = po.air_gap_m;
  return set;
}

struct Outcome {
  double normal_error_deg, normal_std_deg, air_gap_error_m, air_gap_std_m, rms_px;
  Calibration calibration;
};

Outcome Calibrate(const RenderedSet& set, bool use_depth, const char* what) {
  RefractiveCalibrationInput in = set.input;
  if (!use_depth) in.depth.clear();
  RefractiveCalibrationOptions opt;
  opt.initial_air_gap_m = 0.006;  // a poor start (truth 2 mm), port untilted
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  EXPECT_TRUE(r.converged) << r.solver_report;
  EXPECT_TRUE(r.covariance_ok);
  const Housing& h = *r.calibration.housing;
  const std::map<std::string, double> sd = CalibrationStd(r.calibration);
  Outcome o{testing::AngleDeg(PortNormal(h.tilt_rad), set.true_normal),
            sd.count("normal_deg") ? sd.at("normal_deg") : 0.0,
            h.air_gap_m - set.true_air_gap_m,
            sd.count("air_gap_m") ? sd.at("air_gap_m") : 0.0,
            r.calibration.rms_px,
            r.calibration};
  std::printf(
      "%s, %s: normal error %.4f deg (std %.4f), air gap error %+.3f mm (std %.3f), RMS "
      "%.4f px (corner error present %.4f px)%s\n",
      what, use_depth ? "depth-aided" : "image-only", o.normal_error_deg, o.normal_std_deg,
      1e3 * o.air_gap_error_m, 1e3 * o.air_gap_std_m, o.rms_px, set.corner_error_rms_px,
      use_depth ? (", " + std::to_string(r.depth_samples) + " depth samples").c_str() : "");
  return o;
}

// The exact correction (recon's per-pixel inverse, RefractiveCamera::PointFromReportedZ) with a
// calibration: the mean distance of every 4th pixel's corrected point from the true point, for a
// wall facing the camera at `z_m` whose reported Z comes from the true camera.
std::vector<double> ExactCorrectionMae(const RefractiveCamera& truth, const Calibration& c,
                                       const std::vector<double>& walls_z_m) {
  // The calibrated housing in the truth's housing frame (its window).
  Housing housing = *c.housing;
  housing.window_width_m = truth.port().options().window_width_m;
  housing.window_height_m = truth.port().options().window_height_m;
  const RefractiveCamera estimated(c.intrinsics, FlatPort(housing));
  std::vector<double> out;
  for (double z_m : walls_z_m) {
    double sum = 0;
    int n = 0;
    for (int v = 2; v < truth.height(); v += 4)
      for (int u = 2; u < truth.width(); u += 4) {
        const RefractiveCamera::PixelRay& ray = truth.Pixel(u, v);
        if (ray.trace.status != RayStatus::kOk) continue;
        const double s = (z_m - ray.trace.exit_point.z()) / ray.trace.direction_out.z();
        const Eigen::Vector3d p = ray.trace.exit_point + s * ray.trace.direction_out;
        const double z = ReportedZFromPath(truth.port().PathAtOutsideLength(ray.trace, s), ray.xu);
        Eigen::Vector3d q;
        if (!estimated.PointFromReportedZ(u, v, z, &q)) continue;
        sum += (q - p).norm();
        ++n;
      }
    EXPECT_GT(n, 10000);
    out.push_back(sum / std::max(n, 1));
  }
  return out;
}

// Each set is rendered when a test first needs it (ctest runs every test in its own process).
class RenderedBoards : public ::testing::Test {
 protected:
  static const RenderedSet& NoiseFree() {
    static const std::unique_ptr<RenderedSet> set = RenderSet(10, 16, false);
    return *set;
  }
  static const RenderedSet& DefaultNoise() {
    static const std::unique_ptr<RenderedSet> set = RenderSet(10, 4, true);
    return *set;
  }
};

TEST_F(RenderedBoards, NoiseFree) {
  ASSERT_EQ(NoiseFree().input.views.size(), 10u);
  for (bool depth : {false, true}) {
    const Outcome o = Calibrate(NoiseFree(), depth, "noise-free, 16 spp");
    EXPECT_LT(o.rms_px, 0.05);
    EXPECT_LT(o.normal_error_deg, 3.0 * o.normal_std_deg);
    EXPECT_LT(o.normal_std_deg, 0.06);
    if (depth) {
      EXPECT_LT(std::abs(o.air_gap_error_m), 0.2e-3);
    } else {
      EXPECT_LT(std::abs(o.air_gap_error_m), 3.0 * o.air_gap_std_m);
    }
  }
}

TEST_F(RenderedBoards, DefaultNoise) {
  // Also the target "the exact pipeline with the estimated calibration within 0.5 mm mean
  // absolute error of the same pipeline with the true parameters", at its correction stage
  // (ExactCorrectionMae; with the true parameters the error is 0 to rounding). The truth is the
  // rendered images' effective camera (principal point moved by the renderer's sample offset).
  ASSERT_EQ(DefaultNoise().input.views.size(), 10u);
  const RefractiveCamera truth(DefaultNoise().input.air_intrinsics,
                               FlatPort(DefaultNoise().true_port));
  for (bool depth : {false, true}) {
    const Outcome o = Calibrate(DefaultNoise(), depth, "default noise, 4 spp");
    EXPECT_LT(o.rms_px, 1.5 * DefaultNoise().corner_error_rms_px);
    EXPECT_LT(o.normal_error_deg, 3.0 * o.normal_std_deg);
    if (depth) {
      EXPECT_LT(std::abs(o.air_gap_error_m), 0.5e-3);
    } else {
      EXPECT_LT(std::abs(o.air_gap_error_m), 3.0 * o.air_gap_std_m);
    }
    const std::vector<double> walls = {0.4, 0.5, 0.65};
    const std::vector<double> maes = ExactCorrectionMae(truth, o.calibration, walls);
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const double z = walls[w], mae = maes[w];
      if (depth) {
        EXPECT_LT(mae, 0.5e-3) << "wall at " << z << " m";
      }
      std::printf("  exact correction, %s calibration, wall at %.2f m: MAE %.3f mm\n",
                  depth ? "depth-aided" : "image-only", z, 1e3 * mae);
    }
  }
}

}  // namespace
}  // namespace aquatof
