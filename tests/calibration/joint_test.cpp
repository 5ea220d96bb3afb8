// The joint in-air + under-water calibration (refractive.h, RefractiveCalibrationInput::air_views)
// and the in-air calibration as a Gaussian prior (intrinsics_prior_covariance), on exact synthetic
// corners (core's RefractiveCamera; in air the camera without a housing). Oracles: the synthetic
// truth (exact data: the minimum is the truth, 1e-6 relative far above the solver's tolerance);
// the closed form of the prior's Mahalanobis distance; the scatter of repeated noisy calibrations
// against the covariance (chi-square bounds); and the information-form identity: for a problem
// that is linear near its minimum, an in-air calibration's covariance used as a prior gives the
// joint problem's estimate and covariance.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/calibration/refractive.h"
#include "aquatof/calibration/refractive_cost.h"
#include "aquatof/sim/builtin_assets.h"
#include "calibration/calibration_test_util.h"

namespace aquatof {
namespace {

using testing::TrueHousing;
using testing::TwoDistancePoses;

const RefractiveCamera& AirCamera() {
  static const RefractiveCamera camera(Intrinsics::KinectV2(), FlatPort(Housing{}));
  return camera;
}

std::vector<BoardView> AirViews(int count) {
  std::vector<BoardView> views = SyntheticBoardViews(
      AirCamera(), CheckerboardInnerCorners(), testing::BoardPoses(AirCamera(), count, 0.45, 0.7));
  for (BoardView& v : views) v.name = "air/" + v.name;
  return views;
}

void AddNoise(std::vector<BoardView>* views, double sigma_px, std::mt19937_64* rng) {
  std::normal_distribution<double> noise(0.0, sigma_px);
  for (BoardView& v : *views)
    for (Eigen::Vector2d& p : v.image_points) p += Eigen::Vector2d(noise(*rng), noise(*rng));
}

TEST(JointCalibration, ExactCornersRecoverTheIntrinsicsAndTheHousing) {
  // In-air and under-water corners, the intrinsics started 2 % off without distortion, the port
  // untilted at 6 mm: everything is recovered (the in-air views fix the lens; the under-water
  // views the housing).
  const Housing h = TrueHousing(2.5, -1.5, 0.007);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  RefractiveCalibrationInput in;
  in.views = SyntheticBoardViews(camera, CheckerboardInnerCorners(), TwoDistancePoses(10));
  in.air_views = AirViews(10);
  in.air_intrinsics = k;
  in.air_intrinsics.fx_px *= 1.02;
  in.air_intrinsics.fy_px *= 0.985;
  in.air_intrinsics.cx_px += 3.0;
  in.air_intrinsics.k1 = in.air_intrinsics.k2 = in.air_intrinsics.k3 = 0;
  in.nominal = h;
  RefractiveCalibrationOptions opt;
  opt.initial_air_gap_m = 0.006;
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  ASSERT_TRUE(r.converged) << r.solver_report;
  ASSERT_TRUE(r.covariance_ok);
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  const Intrinsics& kg = r.calibration.intrinsics;
  EXPECT_LT(rel(kg.fx_px, k.fx_px), 1e-6);
  EXPECT_LT(rel(kg.fy_px, k.fy_px), 1e-6);
  EXPECT_LT(rel(kg.cx_px, k.cx_px), 1e-6);
  EXPECT_LT(rel(kg.k1, k.k1), 1e-6);
  EXPECT_LT(rel(kg.k3, k.k3), 1e-6);
  EXPECT_LT(rel(r.calibration.housing->air_gap_m, h.air_gap_m), 1e-6);
  EXPECT_LT((r.calibration.housing->tilt_rad - h.tilt_rad).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(r.air_camera_from_board.size(), in.air_views.size());
  // The report: the under-water views, then the in-air ones; the intrinsics' covariance.
  ASSERT_EQ(r.calibration.images.size(), in.views.size() + in.air_views.size());
  EXPECT_EQ(r.calibration.images.back().name, in.air_views.back().name);
  ASSERT_TRUE(r.calibration.intrinsics_covariance.has_value());
  EXPECT_EQ(r.calibration.std.count("fx"), 1u);
}

TEST(JointCalibration, CovarianceMatchesTheScatterOfRepeatedCalibrations) {
  // Oracle: Gaussian corner noise of 0.08 px in both sets, 8 seeded draws; the z-scores of the
  // air gap, both tilts and fx (32 estimates) have an RMS within 0.7-1.3 (chi-square with 32
  // degrees of freedom: > 95 %). Fixed intrinsics would leave fx out and make the air gap's
  // std too small (the in-air error moves it).
  const Housing h = TrueHousing(2.5, -1.5, 0.007);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<BoardView> water =
      SyntheticBoardViews(camera, CheckerboardInnerCorners(), TwoDistancePoses(8));
  const std::vector<BoardView> air = AirViews(8);
  std::mt19937_64 rng(17);
  double z2 = 0;
  int n = 0;
  for (int draw = 0; draw < 8; ++draw) {
    RefractiveCalibrationInput in;
    in.views = water;
    in.air_views = air;
    AddNoise(&in.views, 0.08, &rng);
    AddNoise(&in.air_views, 0.08, &rng);
    in.air_intrinsics = k;
    in.nominal = h;
    RefractiveCalibrationOptions opt;
    opt.loss = "none";
    const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
    ASSERT_TRUE(r.covariance_ok);
    const std::map<std::string, double> sd = CalibrationStd(r.calibration);
    const Housing& got = *r.calibration.housing;
    const double zs[4] = {(got.air_gap_m - h.air_gap_m) / sd.at("air_gap_m"),
                          (got.tilt_rad.x() - h.tilt_rad.x()) / (sd.at("tilt_x_deg") * kDegToRad),
                          (got.tilt_rad.y() - h.tilt_rad.y()) / (sd.at("tilt_y_deg") * kDegToRad),
                          (r.calibration.intrinsics.fx_px - k.fx_px) / sd.at("fx")};
    for (double z : zs) {
      z2 += z * z;
      ++n;
    }
  }
  const double rms_z = std::sqrt(z2 / n);
  std::printf("joint covariance vs scatter: RMS z-score %.2f over %d estimates\n", rms_z, n);
  EXPECT_GT(rms_z, 0.7);
  EXPECT_LT(rms_z, 1.3);
}

TEST(JointCalibration, PriorResidualIsTheMahalanobisDistance) {
  // Oracle: |r|^2 = d^T C^-1 d for d = x - mean, C a random positive definite matrix.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, kIntrinsicsBlockSize, kIntrinsicsBlockSize> a, c;
  for (int i = 0; i < kIntrinsicsBlockSize; ++i)
    for (int j = 0; j < kIntrinsicsBlockSize; ++j) a(i, j) = g(rng);
  c = a * a.transpose() + 0.1 * decltype(c)::Identity();
  const decltype(c) information = c.inverse();
  const decltype(c) w = Eigen::LLT<decltype(c)>(information).matrixL().transpose();
  double mean[kIntrinsicsBlockSize], x[kIntrinsicsBlockSize], r[kIntrinsicsBlockSize];
  Eigen::Matrix<double, kIntrinsicsBlockSize, 1> d;
  for (int i = 0; i < kIntrinsicsBlockSize; ++i) {
    mean[i] = g(rng);
    x[i] = mean[i] + g(rng);
    d(i) = x[i] - mean[i];
  }
  const GaussianPriorFullCost<kIntrinsicsBlockSize> cost(mean, w);
  ASSERT_TRUE(cost(x, r));
  double rr = 0;
  for (double v : r) rr += v * v;
  const double mahalanobis = d.dot(information * d);
  EXPECT_NEAR(rr, mahalanobis, 1e-10 * mahalanobis);
}

TEST(JointCalibration, AnInAirCalibrationAsAPriorMatchesTheJointProblem) {
  // Oracle: the information-form identity. The in-air pinhole calibration of the in-air views
  // (its covariance scaled by its residual variance) as a prior on the intrinsics gives, to the
  // problem's nonlinearity, the joint problem's estimate and standard deviations (corner noise
  // 0.02 px: the estimate within 0.05 of its std, the std within 3 %; measured 0.005 and 0.1 %)
  // for the air gap and fx. Holding the in-air intrinsics
  // fixed instead gives a std that leaves out their uncertainty (smaller than the joint one).
  const Housing h = TrueHousing(2.5, -1.5, 0.007);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  std::mt19937_64 rng(5);
  std::vector<BoardView> water =
      SyntheticBoardViews(camera, CheckerboardInnerCorners(), TwoDistancePoses(10));
  std::vector<BoardView> air = AirViews(12);
  const double sigma_px = 0.02;
  AddNoise(&water, sigma_px, &rng);
  AddNoise(&air, sigma_px, &rng);
  const Calibration in_air = CalibratePinhole(air, 512, 424, {});
  ASSERT_TRUE(in_air.intrinsics_covariance.has_value());

  RefractiveCalibrationOptions opt;
  opt.loss = "none";
  opt.outlier_sigmas = 0;
  opt.corner_sigma_px = opt.air_corner_sigma_px = sigma_px;
  RefractiveCalibrationInput joint_in;
  joint_in.views = water;
  joint_in.air_views = air;
  joint_in.air_intrinsics = in_air.intrinsics;
  joint_in.nominal = h;
  const RefractiveCalibrationResult joint = CalibrateRefractive(joint_in, opt);

  RefractiveCalibrationInput prior_in = joint_in;
  prior_in.air_views.clear();
  RefractiveCalibrationOptions prior_opt = opt;
  prior_opt.refine_intrinsics = true;
  // The pinhole covariance is on the scale of its residual variance per component, sum(r^2) /
  // (2 N - p) = rms^2 N / (2 N - p) (pinhole.cpp; rms over the N corners' |r|); here on the
  // known noise level's scale, as the joint fit is.
  double corners = 0;
  for (const CalibrationImageReport& im : in_air.images) corners += im.corners;
  const double free_parameters = kIntrinsicsBlockSize + kPoseBlockSize * 12.0;
  const double residual_variance =
      in_air.rms_px * in_air.rms_px * corners / (2.0 * corners - free_parameters);
  const double scale = sigma_px * sigma_px / residual_variance;
  prior_opt.intrinsics_prior_covariance = *in_air.intrinsics_covariance * scale;
  const RefractiveCalibrationResult prior = CalibrateRefractive(prior_in, prior_opt);

  RefractiveCalibrationOptions fixed_opt = opt;
  const RefractiveCalibrationResult fixed = CalibrateRefractive(prior_in, fixed_opt);
  ASSERT_TRUE(joint.covariance_ok && prior.covariance_ok && fixed.covariance_ok);
  const auto sj = CalibrationStd(joint.calibration), sp = CalibrationStd(prior.calibration),
             sf = CalibrationStd(fixed.calibration);
  const double gj = joint.calibration.housing->air_gap_m, gp = prior.calibration.housing->air_gap_m;
  std::printf(
      "air gap: joint %.4f mm (std %.4f), prior %.4f mm (std %.4f), fixed intrinsics std %.4f; "
      "fx: joint %.3f (std %.3f), prior %.3f (std %.3f)\n",
      1e3 * gj, 1e3 * sj.at("air_gap_m"), 1e3 * gp, 1e3 * sp.at("air_gap_m"),
      1e3 * sf.at("air_gap_m"), joint.calibration.intrinsics.fx_px, sj.at("fx"),
      prior.calibration.intrinsics.fx_px, sp.at("fx"));
  EXPECT_LT(std::abs(gj - gp), 0.05 * sj.at("air_gap_m"));
  EXPECT_NEAR(sp.at("air_gap_m") / sj.at("air_gap_m"), 1.0, 0.03);
  EXPECT_LT(std::abs(joint.calibration.intrinsics.fx_px - prior.calibration.intrinsics.fx_px),
            0.05 * sj.at("fx"));
  EXPECT_NEAR(sp.at("fx") / sj.at("fx"), 1.0, 0.03);
  EXPECT_LT(sf.at("air_gap_m"), 0.9 * sj.at("air_gap_m"));
}

}  // namespace
}  // namespace aquatof
