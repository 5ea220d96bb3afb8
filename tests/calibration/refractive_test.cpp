// The refractive calibrator on exact synthetic data (no rendering): corners projected through
// core's RefractiveCamera (FlatPort::Connect) and ToF samples made by core's forward model.
// Oracles: the synthetic truth the data were made from (exact data: the minimum is the truth,
// recovered to the solver's tolerance, 1e-6 relative is far above it); core's reference
// implementations for the cost functors (same equations: 1e-9 px / 1e-12 m); Ceres'
// GradientChecker (Ridders' numeric differentiation of the same functor) for the derivatives
// that the one-Newton-step lifts to Jets.
#include "aquatof/calibration/refractive.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "aquatof/calibration/refractive_cost.h"
#include "aquatof/sim/builtin_assets.h"
#include "calibration/calibration_test_util.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::AngleDeg;
using testing::TrueHousing;
using testing::TwoDistancePoses;

std::array<double, kIntrinsicsBlockSize> Block(const Intrinsics& k) {
  return {k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.k1, k.k2, k.p1, k.p2, k.k3};
}

std::array<double, kPoseBlockSize> PoseBlock(const Rigid3& p) {
  const Eigen::AngleAxisd aa(p.rotation);
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  return {r.x(), r.y(), r.z(), p.translation.x(), p.translation.y(), p.translation.z()};
}

TEST(RefractiveCost, DistortionMatchesCore) {
  const Intrinsics k = Intrinsics::KinectV2();
  Intrinsics kt = k;
  kt.p1 = 0.0012;
  kt.p2 = -0.0007;
  const auto b = Block(kt);
  // Core's conversions use the block order the functors document (Block, above, the oracle).
  EXPECT_EQ(IntrinsicsBlock(kt), b);
  EXPECT_EQ(IntrinsicsBlock(IntrinsicsFromBlock(b.data(), Intrinsics{})), b);
  for (double x : {-0.7, -0.2, 0.0, 0.3, 0.65})
    for (double y : {-0.55, 0.0, 0.1, 0.5}) {
      const Eigen::Vector2d ref = Distort(kt, Eigen::Vector2d(x, y));
      double xd = 0, yd = 0;
      DistortT(LensFromBlock(b.data()), x, y, &xd, &yd);
      EXPECT_NEAR(xd, ref.x(), 1e-15);
      EXPECT_NEAR(yd, ref.y(), 1e-15);
    }
}

TEST(RefractiveCost, ResidualsVanishAtTheTruth) {
  // The corner functor reproduces RefractiveCamera::Project and the depth functor
  // RefractiveCamera::PointFromReportedZ (the pixel's ray at the reported Z lies on the board).
  const Housing h = TrueHousing();
  const Housing& po = h;
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(po));
  const auto kb = Block(k);
  const double tilt[2] = {po.tilt_rad.x(), po.tilt_rad.y()};
  const double gap = h.air_gap_m, thickness = h.thickness_m, n_water = h.outside.n_phase;
  RefractiveInverseConstants inv;
  inv.n_port_phase = h.port.n_phase;
  inv.n_port_group = h.port.n_group;
  inv.water_group_per_phase = h.outside.n_group / h.outside.n_phase;
  int checked_corners = 0, checked_depth = 0;
  for (const Rigid3& pose : TwoDistancePoses(6)) {
    const auto pb = PoseBlock(pose);
    for (const Eigen::Vector3d& c : CheckerboardInnerCorners()) {
      const RefractiveCamera::Projection pr = camera.Project(pose * c);
      if (pr.status != RayStatus::kOk) continue;
      const RefractiveCornerCost cost(c, pr.pixel, 1.0, h.port.n_phase);
      double r[2];
      ASSERT_TRUE(cost(kb.data(), tilt, &gap, &thickness, &n_water, pb.data(), r));
      EXPECT_LT(std::hypot(r[0], r[1]), 1e-9);
      ++checked_corners;
    }
    // Depth: integer pixels on the board, the Z an ideal device reports there.
    const Eigen::Vector3d n = pose.rotation * Eigen::Vector3d::UnitZ();
    for (int v = 20; v < camera.height(); v += 37)
      for (int u = 20; u < camera.width(); u += 41) {
        const RefractiveCamera::PixelRay& ray = camera.Pixel(u, v);
        if (ray.trace.status != RayStatus::kOk) continue;
        // Intersect the pixel's outside ray with the board plane, then report its Z.
        const double s =
            n.dot(pose.translation - ray.trace.exit_point) / n.dot(ray.trace.direction_out);
        if (!(s > 0)) continue;
        const double path = camera.port().PathAtOutsideLength(ray.trace, s);
        const double z = ReportedZFromPath(path, ray.xu);
        const RefractiveDepthCost cost(u, v, z, 1.0, inv);
        double r = 1;
        ASSERT_TRUE(cost(kb.data(), tilt, &gap, &thickness, &n_water, pb.data(), &r));
        EXPECT_LT(std::abs(r), 1e-11);
        Eigen::Vector3d ref;
        ASSERT_TRUE(camera.PointFromReportedZ(u, v, z, &ref));
        EXPECT_LT(std::abs(n.dot(ref - pose.translation)), 1e-11);
        ++checked_depth;
      }
  }
  EXPECT_GT(checked_corners, 150);
  EXPECT_GT(checked_depth, 50);
}

// Max over residuals and parameters of |J_autodiff - J_numeric| / max(1, |J_numeric|), J_numeric
// by fourth-order central differences of the functor evaluated in double (step 1e-4 of each
// parameter's scale: truncation O(h^4), rounding ~1e-12 / h).
double MaxJacobianError(const ceres::CostFunction& cost, std::vector<std::vector<double>> params,
                        const std::vector<std::vector<double>>& scales) {
  const int nr = cost.num_residuals();
  std::vector<const double*> ptrs;
  for (const auto& p : params) ptrs.push_back(p.data());
  std::vector<std::vector<double>> jac(params.size());
  std::vector<double*> jptrs;
  for (std::size_t b = 0; b < params.size(); ++b) {
    jac[b].resize(params[b].size() * static_cast<std::size_t>(nr));
    jptrs.push_back(jac[b].data());
  }
  std::vector<double> r(static_cast<std::size_t>(nr)), rp(r.size()), rm(r.size()), rp2(r.size()),
      rm2(r.size());
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  double worst = 0;
  for (std::size_t b = 0; b < params.size(); ++b)
    for (std::size_t i = 0; i < params[b].size(); ++i) {
      const double x0 = params[b][i], h = 1e-4 * scales[b][i];
      auto eval = [&](double x, std::vector<double>* out) {
        params[b][i] = x;
        ptrs[b] = params[b].data();
        EXPECT_TRUE(cost.Evaluate(ptrs.data(), out->data(), nullptr));
        params[b][i] = x0;
      };
      eval(x0 + h, &rp);
      eval(x0 - h, &rm);
      eval(x0 + 2 * h, &rp2);
      eval(x0 - 2 * h, &rm2);
      for (int k = 0; k < nr; ++k) {
        const std::size_t kk = static_cast<std::size_t>(k);
        const double fd = (8.0 * (rp[kk] - rm[kk]) - (rp2[kk] - rm2[kk])) / (12.0 * h);
        const double ad = jac[b][kk * params[b].size() + i];
        worst = std::max(worst, std::abs(ad - fd) / std::max(1.0, std::abs(fd)));
      }
    }
  return worst;
}

TEST(RefractiveCost, JacobiansMatchNumericDifferentiation) {
  // The air-angle sine and the undistortion are solved in double and lifted to Jets by one
  // Newton step; the numeric differences re-solve at every probe.
  const Housing h = TrueHousing();
  const Housing& po = h;
  Intrinsics k = Intrinsics::KinectV2();
  k.p1 = 0.001;
  k.p2 = -0.0005;
  const auto kb = Block(k);
  Rigid3 pose;
  pose.rotation = Eigen::Quaterniond(RotationFromXyzFixed(Eigen::Vector3d(0.3, -0.2, 0.1)));
  pose.translation = Eigen::Vector3d(0.05, -0.03, 0.5);
  const auto pb = PoseBlock(pose);
  const std::vector<std::vector<double>> params = {
      {kb.begin(), kb.end()}, {po.tilt_rad.x(), po.tilt_rad.y()},
      {h.air_gap_m},          {h.thickness_m},
      {h.outside.n_phase},    {pb.begin(), pb.end()}};
  const std::vector<std::vector<double>> scales = {{365, 365, 260, 205, 0.1, 0.1, 0.01, 0.01, 0.1},
                                                   {0.05, 0.05},
                                                   {0.002},
                                                   {0.003},
                                                   {1.0},
                                                   {1, 1, 1, 0.1, 0.1, 0.5}};
  for (const Eigen::Vector3d& c :
       {Eigen::Vector3d(0.075, -0.09, 0), Eigen::Vector3d(-0.105, 0.06, 0)}) {
    std::unique_ptr<ceres::CostFunction> cost(
        RefractiveCornerCost::Create(c, Eigen::Vector2d(300, 200), 0.5, h.port.n_phase));
    EXPECT_LT(MaxJacobianError(*cost, params, scales), 1e-7);
  }
  RefractiveInverseConstants inv;
  inv.n_port_phase = h.port.n_phase;
  inv.n_port_group = h.port.n_group;
  inv.water_group_per_phase = h.outside.n_group / h.outside.n_phase;
  for (const Eigen::Vector2d& px :
       {Eigen::Vector2d(40, 30), Eigen::Vector2d(260, 212), Eigen::Vector2d(480, 400)}) {
    std::unique_ptr<ceres::CostFunction> cost(
        RefractiveDepthCost::Create(px.x(), px.y(), 0.62, 0.002, inv));
    EXPECT_LT(MaxJacobianError(*cost, params, scales), 1e-7);
  }
}

// Exact corners of `poses` through the true camera.
std::vector<BoardView> ExactViews(const RefractiveCamera& camera,
                                  const std::vector<Rigid3>& poses) {
  return SyntheticBoardViews(camera, CheckerboardInnerCorners(), poses);
}

void ExpectPosesRecovered(const std::vector<Rigid3>& truth, const std::vector<Rigid3>& got,
                          double tolerance) {
  ASSERT_EQ(truth.size(), got.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_LT((got[i].translation - truth[i].translation).norm() / truth[i].translation.norm(),
              tolerance)
        << "view " << i;
    EXPECT_LT(got[i].rotation.angularDistance(truth[i].rotation), tolerance) << "view " << i;
  }
}

TEST(RefractiveCalibration, ExactCornersRecoverTheHousingFromAPoorStart) {
  // Truth: port tilted (1.5, -0.8) deg, air gap 2 mm. Start: port untilted, air gap 8 mm; the
  // board poses from the virtual central camera (refractive.h). Image-only, in-air intrinsics
  // known.
  const Housing h = TrueHousing();
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<Rigid3> poses = TwoDistancePoses(10);
  RefractiveCalibrationInput in;
  in.views = ExactViews(camera, poses);
  in.air_intrinsics = k;
  in.nominal = h;
  RefractiveCalibrationOptions opt;
  opt.initial_air_gap_m = 0.008;
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  ASSERT_TRUE(r.converged) << r.solver_report;
  const Housing& got = *r.calibration.housing;
  EXPECT_LT(std::abs(got.air_gap_m - h.air_gap_m) / h.air_gap_m, 1e-6) << got.air_gap_m;
  const Eigen::Vector2d tilt = h.tilt_rad;
  EXPECT_LT(
      (r.calibration.housing->tilt_rad - tilt).cwiseAbs().maxCoeff() / tilt.cwiseAbs().minCoeff(),
      1e-6)
      << r.calibration.housing->tilt_rad.transpose() / kDegToRad;
  ExpectPosesRecovered(poses, r.camera_from_board, 1e-6);
  EXPECT_LT(r.calibration.rms_px, 1e-6);
  std::printf(
      "exact corners, housing: air gap rel. error %.2e, tilt error (%.2e, %.2e) rad, "
      "rms %.2e px, %d iterations\n",
      std::abs(got.air_gap_m - h.air_gap_m) / h.air_gap_m,
      r.calibration.housing->tilt_rad.x() - tilt.x(),
      r.calibration.housing->tilt_rad.y() - tilt.y(), r.calibration.rms_px, r.iterations);
}

TEST(RefractiveCalibration, ExactCornersRecoverIntrinsicsHousingAndWaterIndex) {
  // Everything free but the port thickness (image-only it is nearly interchangeable with the
  // air gap; see the depth-aided test): intrinsics from a 2 % wrong focal length, a shifted
  // principal point and no distortion; the water index 2 % low; port untilted, gap 6 mm.
  const Housing h = TrueHousing(-2.0, 1.2, 0.0025);
  Intrinsics k = Intrinsics::KinectV2();
  k.p1 = 0.0008;
  k.p2 = -0.0004;
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<Rigid3> poses = TwoDistancePoses(16, 0.40, 0.62);
  RefractiveCalibrationInput in;
  in.views = ExactViews(camera, poses);
  in.air_intrinsics = k;
  in.air_intrinsics.fx_px *= 1.02;
  in.air_intrinsics.fy_px *= 0.985;
  in.air_intrinsics.cx_px += 3.0;
  in.air_intrinsics.cy_px -= 2.0;
  in.air_intrinsics.k1 = in.air_intrinsics.k2 = in.air_intrinsics.k3 = 0;
  in.air_intrinsics.p1 = in.air_intrinsics.p2 = 0;
  in.nominal = h;
  in.nominal.outside.n_phase = 0.98 * h.outside.n_phase;  // a start 2 % low
  RefractiveCalibrationOptions opt;
  opt.refine_intrinsics = true;
  opt.refine_water_index = true;
  opt.initial_air_gap_m = 0.006;
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  ASSERT_TRUE(r.converged) << r.solver_report;
  const Housing& got = *r.calibration.housing;
  const Intrinsics& kg = r.calibration.intrinsics;
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(got.air_gap_m, h.air_gap_m), 1e-6) << got.air_gap_m;
  EXPECT_LT(rel(got.outside.n_phase, h.outside.n_phase), 1e-6) << got.outside.n_phase;
  const Eigen::Vector2d tilt = h.tilt_rad;
  EXPECT_LT(
      (r.calibration.housing->tilt_rad - tilt).cwiseAbs().maxCoeff() / tilt.cwiseAbs().minCoeff(),
      1e-6);
  EXPECT_LT(rel(kg.fx_px, k.fx_px), 1e-6);
  EXPECT_LT(rel(kg.fy_px, k.fy_px), 1e-6);
  EXPECT_LT(rel(kg.cx_px, k.cx_px), 1e-6);
  EXPECT_LT(rel(kg.cy_px, k.cy_px), 1e-6);
  EXPECT_LT(rel(kg.k1, k.k1), 1e-6);
  EXPECT_LT(rel(kg.k2, k.k2), 1e-6);
  EXPECT_LT(rel(kg.k3, k.k3), 1e-6);
  EXPECT_LT(rel(kg.p1, k.p1), 1e-6);
  EXPECT_LT(rel(kg.p2, k.p2), 1e-6);
  ExpectPosesRecovered(poses, r.camera_from_board, 1e-6);
  std::printf(
      "exact corners, everything: rel. errors gap %.1e n_water %.1e fx %.1e k1 %.1e "
      "k3 %.1e p2 %.1e, %d iterations\n",
      rel(got.air_gap_m, h.air_gap_m), rel(got.outside.n_phase, h.outside.n_phase),
      rel(kg.fx_px, k.fx_px), rel(kg.k1, k.k1), rel(kg.k3, k.k3), rel(kg.p2, k.p2), r.iterations);
}

TEST(RefractiveCalibration, BadInputIsAnInputError) {
  // Oracle: refractive.h's contract (InputError naming the problem, nothing solved).
  const Housing h = TrueHousing();
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  RefractiveCalibrationInput in;
  in.air_intrinsics = k;
  in.nominal = h;
  const RefractiveCalibrationOptions opt;
  // Too few boards.
  in.views = ExactViews(camera, TwoDistancePoses(2));
  EXPECT_NE(testing::ErrorOf([&] { CalibrateRefractive(in, opt); }).find("too few boards"),
            std::string::npos);
  // Parallel boards at one distance, only moved sideways.
  std::vector<Rigid3> parallel;
  for (int i = 0; i < 6; ++i) {
    Rigid3 p;
    p.translation = Eigen::Vector3d(0.02 * (i - 3), 0.015 * (i % 2), 0.5);
    parallel.push_back(p);
  }
  in.views = ExactViews(camera, parallel);
  EXPECT_NE(testing::ErrorOf([&] { CalibrateRefractive(in, opt); }).find("degenerate board poses"),
            std::string::npos);
  // Depth samples for some views only.
  in.views = ExactViews(camera, TwoDistancePoses(6));
  in.depth.resize(2);
  EXPECT_NE(testing::ErrorOf([&] { CalibrateRefractive(in, opt); }).find("every view or none"),
            std::string::npos);
  // An option out of range names its field.
  in.depth.clear();
  RefractiveCalibrationOptions bad;
  bad.loss = "l1";
  EXPECT_NE(testing::ErrorOf([&] { CalibrateRefractive(in, bad); }).find("refractive.loss"),
            std::string::npos);
}

// The Z an ideal device reports at integer pixels whose ray hits the board's plane within the
// board (the exact forward model: the pixel's traced ray, the group path to the plane).
std::vector<DepthSample> ExactDepthSamples(const RefractiveCamera& camera, const Rigid3& pose,
                                           int stride) {
  std::vector<DepthSample> out;
  const Eigen::Vector3d n = pose.rotation * Eigen::Vector3d::UnitZ();
  for (int v = stride / 2; v < camera.height(); v += stride)
    for (int u = stride / 2; u < camera.width(); u += stride) {
      const RefractiveCamera::PixelRay& ray = camera.Pixel(u, v);
      if (ray.trace.status != RayStatus::kOk) continue;
      const double s =
          n.dot(pose.translation - ray.trace.exit_point) / n.dot(ray.trace.direction_out);
      const Eigen::Vector3d p_board =
          pose.Inverse() * (ray.trace.exit_point + s * ray.trace.direction_out);
      if (!(s > 0) || std::abs(p_board.x()) > 0.12 || std::abs(p_board.y()) > 0.135) continue;
      out.push_back({double(u), double(v),
                     ReportedZFromPath(camera.port().PathAtOutsideLength(ray.trace, s), ray.xu)});
    }
  return out;
}

TEST(RefractiveCalibration, ExactDepthSamplesRecoverAirGapAndThickness) {
  // Depth-aided: the ToF range pins the axial lengths that the image leaves nearly free, so the
  // port thickness can be estimated too (no prior). Start: gap 6 mm, thickness 5 mm, untilted.
  const Housing h = TrueHousing(0.7, 1.9, 0.0015);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<Rigid3> poses = TwoDistancePoses(8);
  RefractiveCalibrationInput in;
  in.views = ExactViews(camera, poses);
  for (const Rigid3& p : poses) in.depth.push_back(ExactDepthSamples(camera, p, 12));
  in.air_intrinsics = k;
  in.nominal = h;
  in.nominal.thickness_m = 0.005;
  RefractiveCalibrationOptions opt;
  opt.initial_air_gap_m = 0.006;
  opt.refine_thickness = true;
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  ASSERT_TRUE(r.converged) << r.solver_report;
  const Housing& got = *r.calibration.housing;
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(got.air_gap_m, h.air_gap_m), 1e-6) << got.air_gap_m;
  EXPECT_LT(rel(got.thickness_m, h.thickness_m), 1e-6) << got.thickness_m;
  const Eigen::Vector2d tilt = h.tilt_rad;
  EXPECT_LT(
      (r.calibration.housing->tilt_rad - tilt).cwiseAbs().maxCoeff() / tilt.cwiseAbs().minCoeff(),
      1e-6);
  ExpectPosesRecovered(poses, r.camera_from_board, 1e-6);
  EXPECT_GT(r.depth_samples, 8 * 100);
  EXPECT_LT(r.depth_rms_m, 1e-9);
  std::printf(
      "exact corners + depth: rel. errors gap %.1e thickness %.1e, %d depth samples, "
      "%d iterations\n",
      rel(got.air_gap_m, h.air_gap_m), rel(got.thickness_m, h.thickness_m), r.depth_samples,
      r.iterations);
}

TEST(RefractiveCalibration, StartsFromTheUnderwaterPinholeWithoutAirIntrinsics) {
  // No in-air calibration: the intrinsics start from the thesis's under-water pinhole
  // calibration of the same corners (focal length / n_water, no distortion) and are refined
  // with everything else. Exact corners: the truth is recovered (1e-6 relative).
  const Housing h = TrueHousing(1.0, 2.0, 0.003);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<Rigid3> poses = TwoDistancePoses(14, 0.40, 0.62);
  RefractiveCalibrationInput in;
  in.views = ExactViews(camera, poses);
  const Calibration pinhole = CalibratePinhole(in.views, k.width_px, k.height_px, {});
  EXPECT_GT(pinhole.intrinsics.fx_px / k.fx_px, 1.25);  // the thesis's x1.33
  in.air_intrinsics = AirIntrinsicsFromUnderwaterPinhole(pinhole.intrinsics, h.outside.n_phase);
  in.nominal = h;
  RefractiveCalibrationOptions opt;
  opt.refine_intrinsics = true;
  opt.initial_air_gap_m = 0.008;
  const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
  ASSERT_TRUE(r.converged) << r.solver_report;
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(r.calibration.housing->air_gap_m, h.air_gap_m), 1e-6);
  EXPECT_LT(testing::AngleDeg(PortNormal(r.calibration.housing->tilt_rad), PortNormal(h.tilt_rad)),
            1e-6);
  EXPECT_LT(rel(r.calibration.intrinsics.fx_px, k.fx_px), 1e-6);
  EXPECT_LT(rel(r.calibration.intrinsics.k2, k.k2), 1e-6);
  std::printf(
      "from the under-water pinhole (fx %.1f px, start %.1f px): fx rel. error %.1e, "
      "air gap rel. error %.1e\n",
      pinhole.intrinsics.fx_px, in.air_intrinsics.fx_px,
      rel(r.calibration.intrinsics.fx_px, k.fx_px),
      rel(r.calibration.housing->air_gap_m, h.air_gap_m));
}

TEST(RefractiveCalibration, CovarianceMatchesTheScatterOfRepeatedCalibrations) {
  // Oracle: with Gaussian corner noise of known sigma, the estimates of repeated calibrations
  // (independent noise draws) scatter as ceres::Covariance says: the RMS of the z-scores
  // (error / std) over 8 draws and 3 quantities is 1 within its sampling spread (chi-square,
  // 24 degrees of freedom: 0.7-1.3 holds with > 95 % probability; the draws are seeded, so the
  // test is deterministic).
  const Housing h = TrueHousing(1.5, -0.8, 0.002);
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  const std::vector<BoardView> exact = ExactViews(camera, TwoDistancePoses(8));
  const Eigen::Vector2d tilt = h.tilt_rad;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  double z2 = 0;
  int n = 0;
  for (int draw = 0; draw < 8; ++draw) {
    RefractiveCalibrationInput in;
    in.views = exact;
    for (BoardView& v : in.views)
      for (Eigen::Vector2d& p : v.image_points) p += Eigen::Vector2d(noise(rng), noise(rng));
    in.air_intrinsics = k;
    in.nominal = h;
    RefractiveCalibrationOptions opt;
    opt.loss = "none";
    const RefractiveCalibrationResult r = CalibrateRefractive(in, opt);
    ASSERT_TRUE(r.covariance_ok);
    const std::map<std::string, double> sd = CalibrationStd(r.calibration);
    const double zs[3] = {
        (r.calibration.housing->air_gap_m - h.air_gap_m) / sd.at("air_gap_m"),
        (r.calibration.housing->tilt_rad.x() - tilt.x()) / (sd.at("tilt_x_deg") * kDegToRad),
        (r.calibration.housing->tilt_rad.y() - tilt.y()) / (sd.at("tilt_y_deg") * kDegToRad)};
    for (double z : zs) {
      z2 += z * z;
      ++n;
    }
  }
  const double rms_z = std::sqrt(z2 / n);
  EXPECT_GT(rms_z, 0.7);
  EXPECT_LT(rms_z, 1.3);
  std::printf("covariance vs scatter: RMS z-score %.2f over %d estimates\n", rms_z, n);
}

TEST(RefractiveCalibration, RobustLossIgnoresMisdetectedCorners) {
  // Oracle: the same calibration without the outliers. Corners with 0.05 px noise; then four
  // corners of two views moved by 3-6 px (misdetections). With the defaults (Huber loss, then
  // corners beyond 5 sigma left out) exactly those four are rejected and the housing moves by a
  // small fraction of its noise-driven uncertainty; plain least squares moves it by many times
  // that.
  const Housing h = TrueHousing();
  const Intrinsics k = Intrinsics::KinectV2();
  const RefractiveCamera camera(k, FlatPort(h));
  RefractiveCalibrationInput clean;
  clean.views = ExactViews(camera, TwoDistancePoses(10));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> small(0.0, 0.05);
  for (BoardView& v : clean.views)
    for (Eigen::Vector2d& p : v.image_points) p += Eigen::Vector2d(small(rng), small(rng));
  clean.air_intrinsics = k;
  clean.nominal = h;
  RefractiveCalibrationInput dirty = clean;
  dirty.views[1].image_points[5] += Eigen::Vector2d(4.0, -3.0);
  dirty.views[1].image_points[20] += Eigen::Vector2d(-5.0, 2.0);
  dirty.views[6].image_points[0] += Eigen::Vector2d(6.0, 0.0);
  dirty.views[6].image_points[33] += Eigen::Vector2d(0.0, 3.0);
  RefractiveCalibrationOptions huber, plain;
  plain.loss = "none";
  plain.outlier_sigmas = 0;
  const RefractiveCalibrationResult reference = CalibrateRefractive(clean, huber);
  const RefractiveCalibrationResult robust = CalibrateRefractive(dirty, huber);
  const RefractiveCalibrationResult least_squares = CalibrateRefractive(dirty, plain);
  auto normal_shift = [&](const RefractiveCalibrationResult& r) {
    return testing::AngleDeg(PortNormal(r.calibration.housing->tilt_rad),
                             PortNormal(reference.calibration.housing->tilt_rad));
  };
  auto gap_shift = [&](const RefractiveCalibrationResult& r) {
    return std::abs(r.calibration.housing->air_gap_m - reference.calibration.housing->air_gap_m);
  };
  const double normal_std = CalibrationStd(reference.calibration).at("normal_deg");
  const double gap_std = CalibrationStd(reference.calibration).at("air_gap_m");
  EXPECT_EQ(robust.outlier_corners, 4);
  EXPECT_LT(normal_shift(robust), 0.2 * normal_std);
  EXPECT_LT(gap_shift(robust), 0.2 * gap_std);
  EXPECT_GT(normal_shift(least_squares), 2.0 * normal_std);
  std::printf(
      "outliers: the housing moves by %.4f deg / %.3f mm with the defaults, %.4f deg / "
      "%.3f mm with plain least squares (std %.4f deg / %.3f mm)\n",
      normal_shift(robust), 1e3 * gap_shift(robust), normal_shift(least_squares),
      1e3 * gap_shift(least_squares), normal_std, 1e3 * gap_std);
}

}  // namespace
}  // namespace aquatof
