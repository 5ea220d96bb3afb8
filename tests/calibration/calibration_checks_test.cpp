// The warnings of calibration_checks.h. Oracles: hand-placed corners for the image grid; for
// the condition check the closed form of a radial lens (removing k3 moves an image corner by
// fx k3 r^7, r the corner's undistorted radius, found by bisection on the polynomial) against
// the documented thresholds (std > value / 2 and a move > 1 px of the farthest corner); synthetic
// board sets of known quality (exact Kinect v2 corners plus 0.1 px Gaussian noise): boards only in
// the middle of the image (the known-bad coverage) and the shipped scenes' pose files
// (scenes/board_*_poses.txt), which must give no warning and intrinsics within 4 standard
// deviations of the camera's.
#include "aquatof/calibration/calibration_checks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "aquatof/core/rng.h"
#include "aquatof/sim/builtin_assets.h"
#include "aquatof/sim/trajectory.h"
#include "calibration/calibration_test_util.h"

namespace aquatof {
namespace {

bool Mentions(const std::vector<std::string>& warnings, const std::string& text) {
  for (const std::string& w : warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(CalibrationChecks, EmptyCellsOfTheImageGridAreNamed) {
  // 512 x 424: cells 0-170.2, 170.2-340.8, 340.8-511 px in u (pixel centres at integers).
  BoardView v;
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(10, 10), Eigen::Vector2d(200, 10), Eigen::Vector2d(20, 200),
        Eigen::Vector2d(256, 212), Eigen::Vector2d(500, 200), Eigen::Vector2d(10, 400),
        Eigen::Vector2d(510, 423)})
    v.image_points.push_back(p);
  EXPECT_EQ(EmptyImageCells({v}, 512, 424), (std::vector<std::string>{"top-right", "bottom"}));
  const std::optional<std::string> w = CoverageWarning({v}, 512, 424);
  ASSERT_TRUE(w.has_value());
  EXPECT_NE(w->find("2 of the 9 cells"), std::string::npos) << *w;
  EXPECT_NE(w->find("(top-right, bottom)"), std::string::npos) << *w;
  v.image_points.push_back({400, 100});  // top-right
  v.image_points.push_back({300, 350});  // bottom
  EXPECT_FALSE(CoverageWarning({v}, 512, 424).has_value());
}

// The undistorted radius of distorted radius rd under a radial lens (bisection).
double UndistortedRadius(const Intrinsics& k, double rd) {
  auto f = [&](double r) {
    const double r2 = r * r;
    return r * (1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3)));
  };
  double lo = 0, hi = 2 * rd;
  for (int i = 0; i < 100; ++i) (f(0.5 * (lo + hi)) < rd ? lo : hi) = 0.5 * (lo + hi);
  return lo;
}

TEST(CalibrationChecks, AnUndeterminedCoefficientThatMattersIsIllConditioned) {
  const Intrinsics k = Intrinsics::KinectV2();  // radial, fx = fy
  // The largest move over the four image corners (pixel centres at 0 and width - 1).
  auto k3_shift_px = [](const Intrinsics& lens) {
    double shift = 0;
    for (double u : {0.0, lens.width_px - 1.0})
      for (double v : {0.0, lens.height_px - 1.0}) {
        const double rd = std::hypot(u - lens.cx_px, v - lens.cy_px) / lens.fx_px;
        shift = std::max(shift,
                         lens.fx_px * std::abs(lens.k3) * std::pow(UndistortedRadius(lens, rd), 7));
      }
    return shift;
  };
  ASSERT_GT(k3_shift_px(k), 1.0);  // k3 matters at the corners of this lens
  std::printf("removing k3 = %.4f moves the corners by up to %.1f px\n", k.k3, k3_shift_px(k));
  // std above half the value: warned, naming k3 and its move.
  const std::vector<std::string> bad = DistortionConditionWarnings(k, {{"k3", 0.06}});
  ASSERT_EQ(bad.size(), 1u);
  EXPECT_NE(bad[0].find("k3 = 0.0975 with a std of 0.06"), std::string::npos) << bad[0];
  char shift[32];
  std::snprintf(shift, sizeof shift, "%.3g px", k3_shift_px(k));
  EXPECT_NE(bad[0].find(shift), std::string::npos) << bad[0] << " (expected " << shift << ")";
  // Determined (std below half the value): nothing.
  EXPECT_TRUE(DistortionConditionWarnings(k, {{"k3", 0.04}, {"k1", 0.004}}).empty());
  // Undetermined but negligible: k3 = 0.001 (with k2 = 0: a lens one-to-one over the image)
  // moves the corners by 0.2 px.
  Intrinsics small = k;
  small.k2 = 0;
  small.k3 = 0.001;
  ASSERT_LT(k3_shift_px(small), 1.0);
  EXPECT_TRUE(DistortionConditionWarnings(small, {{"k3", 0.01}}).empty());
  // A zero coefficient moves nothing, whatever its std.
  EXPECT_TRUE(DistortionConditionWarnings(k, {{"p1", 1.0}, {"p2", 1.0}}).empty());
}

// Exact corners of builtin:checkerboard seen by the bare Kinect v2 in air, plus `noise_px`.
std::vector<BoardView> NoisyViews(const std::vector<Rigid3>& camera_from_board, double noise_px) {
  Housing bare;
  bare.present = false;
  const RefractiveCamera bare_camera(Intrinsics::KinectV2(), FlatPort(bare));
  std::vector<BoardView> views =
      SyntheticBoardViews(bare_camera, CheckerboardInnerCorners(), camera_from_board);
  const RandomStream rng(19, 2);
  std::uint64_t n = 0;
  for (BoardView& v : views)
    for (Eigen::Vector2d& p : v.image_points) {
      p.x() += noise_px * rng.Normal(n++);
      p.y() += noise_px * rng.Normal(n++);
    }
  return views;
}

TEST(CalibrationChecks, BoardsOnlyInTheMiddleOfTheImageAreWarned) {
  // The known-bad set: 12 tilted boards at 0.5-0.6 m, moved by at most 3 cm off the axis (an
  // orbit about the board): their corners stay within the middle of the image.
  std::vector<Rigid3> poses;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12;
    Rigid3 p;
    p.rotation = Eigen::Quaterniond(
        RotationFromXyzFixed(Eigen::Vector3d(0.4 * std::sin(a), 0.4 * std::cos(a), 0.1 * a)));
    p.translation = Eigen::Vector3d(0.03 * std::cos(a), 0.03 * std::sin(a), 0.5 + 0.01 * i);
    poses.push_back(p);
  }
  const std::vector<BoardView> views = NoisyViews(poses, 0.1);
  const Calibration c = CalibratePinhole(views, 512, 424, {});
  const std::vector<std::string> w = CalibrationWarnings(c, views);
  for (const std::string& s : w) std::printf("warning: %s\n", s.c_str());
  const std::vector<std::string> empty = EmptyImageCells(views, 512, 424);
  for (const char* cell : {"top-left", "top-right", "bottom-left", "bottom-right"})
    EXPECT_NE(std::find(empty.begin(), empty.end(), cell), empty.end()) << cell;
  EXPECT_EQ(std::find(empty.begin(), empty.end(), "centre"), empty.end());
  EXPECT_TRUE(Mentions(w, "the boards do not cover the image"));
  // The distortion is extrapolated to the corners: k3 is not determined by these boards.
  EXPECT_TRUE(Mentions(w, "ill-conditioned: k3") || Mentions(w, "folds back")) << c.std.at("k3");
}

// The camera_from_board poses of a shipped board scene's pose file (world_from_camera, the
// board at the origin).
std::vector<Rigid3> ShippedPoses(const std::string& medium) {
  std::vector<Rigid3> poses;
  for (const TimedPose& p : ReadTumTrajectory(std::string(AQUATOF_SOURCE_DIR) + "/scenes/board_" +
                                              medium + "_poses.txt"))
    poses.push_back(p.world_from_camera.Inverse());
  return poses;
}

TEST(CalibrationChecks, TheShippedInAirPosesDetermineTheLens) {
  const std::vector<BoardView> views = NoisyViews(ShippedPoses("air"), 0.1);
  ASSERT_EQ(views.size(), 18u);
  for (const BoardView& v : views) ASSERT_EQ(v.image_points.size(), 42u) << v.name;
  const Calibration c = CalibratePinhole(views, 512, 424, {});
  const std::vector<std::string> w = CalibrationWarnings(c, views);
  for (const std::string& s : w) ADD_FAILURE() << s;
  const Intrinsics truth = Intrinsics::KinectV2();
  const Intrinsics& k = c.intrinsics;
  const std::pair<const char*, std::pair<double, double>> params[] = {
      {"fx", {k.fx_px, truth.fx_px}}, {"fy", {k.fy_px, truth.fy_px}},
      {"cx", {k.cx_px, truth.cx_px}}, {"cy", {k.cy_px, truth.cy_px}},
      {"k1", {k.k1, truth.k1}},       {"k2", {k.k2, truth.k2}},
      {"p1", {k.p1, truth.p1}},       {"p2", {k.p2, truth.p2}},
      {"k3", {k.k3, truth.k3}}};
  for (const auto& [key, values] : params) {
    const double sd = c.std.at(key);
    EXPECT_LT(std::abs(values.first - values.second), 4 * sd) << key;
    std::printf("%s %.5f (truth %.5f, std %.5f)\n", key, values.first, values.second, sd);
  }
  // And k3 is determined: its std well below its value.
  EXPECT_LT(c.std.at("k3"), 0.5 * std::abs(truth.k3));
}

}  // namespace
}  // namespace aquatof
