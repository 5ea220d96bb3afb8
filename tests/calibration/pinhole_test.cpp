// The pinhole calibration (calibration/pinhole.h). Oracles: synthetic truth (exact corners of a
// bare camera: the model is exact, so the fit must return the camera's intrinsics), OpenCV's
// calibrateCamera (the reference implementation of the same least-squares problem: model,
// start, unweighted pixel residuals), and determinism (a function of the views alone).
#include "aquatof/calibration/pinhole.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <opencv2/calib3d.hpp>
#include <thread>

#include "aquatof/calibration/refractive_cost.h"
#include "aquatof/core/error.h"
#include "aquatof/core/rng.h"
#include "aquatof/sim/builtin_assets.h"
#include "calibration_test_util.h"

namespace aquatof {
namespace {

using testing::BoardSceneOptions;
using testing::MakeBoardRenderer;

const char* const kKeys[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};

double Coefficient(const Intrinsics& k, int i) {
  const double v[] = {k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.k1, k.k2, k.p1, k.p2, k.k3};
  return v[i];
}

// The board of builtin:checkerboard at the thesis's calibration poses around `distance_m`, seen
// by the camera of a board scene, with Gaussian corner noise of `noise_px` (0: exact corners),
// rounded to float unless !round_to_float.
std::vector<BoardView> Views(bool water, double distance_m, double noise_px,
                             bool round_to_float = true) {
  BoardSceneOptions o;
  o.water = water;
  o.housing = water;
  const auto board = MakeBoardRenderer(o);
  std::vector<BoardView> views = SyntheticBoardViews(board.camera(), CheckerboardInnerCorners(),
                                                     CalibrationBoardPoses(distance_m, 25, 20));
  const RandomStream rng(11, 5);
  std::uint64_t k = 0;
  for (BoardView& v : views)
    for (Eigen::Vector2d& p : v.image_points) {
      p.x() += noise_px * rng.Normal(k++);
      p.y() += noise_px * rng.Normal(k++);
    }
  // Values a float holds exactly, so that OpenCV (which takes floats) sees the same views.
  for (BoardView& v : views) {
    if (!round_to_float) break;
    for (Eigen::Vector2d& p : v.image_points) p = p.cast<float>().cast<double>();
    for (Eigen::Vector3d& p : v.object_points) p = p.cast<float>().cast<double>();
  }
  return views;
}

struct OpenCvResult {
  Intrinsics k;
  double std[9] = {};
  double rms_px = 0;               // as calibrateCamera reports it
  double rms_in_our_model_px = 0;  // its parameters in our corner model
};

// cv::calibrateCamera on the same views (float points, as OpenCV takes them), the criteria the
// project used with it: 200 iterations, eps 1e-12.
OpenCvResult CalibrateWithOpenCv(const std::vector<BoardView>& views, int width, int height) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const BoardView& v : views) {
    object.emplace_back();
    image.emplace_back();
    for (std::size_t i = 0; i < v.image_points.size(); ++i) {
      object.back().emplace_back(static_cast<float>(v.object_points[i].x()),
                                 static_cast<float>(v.object_points[i].y()), 0.0f);
      image.back().emplace_back(static_cast<float>(v.image_points[i].x()),
                                static_cast<float>(v.image_points[i].y()));
    }
  }
  cv::Mat camera, dist, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  OpenCvResult r;
  r.rms_px = cv::calibrateCamera(
      object, image, cv::Size(width, height), camera, dist, rvecs, tvecs, std_intrinsics,
      std_extrinsics, per_view, 0,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
  r.k.fx_px = camera.at<double>(0, 0);
  r.k.fy_px = camera.at<double>(1, 1);
  r.k.cx_px = camera.at<double>(0, 2);
  r.k.cy_px = camera.at<double>(1, 2);
  r.k.k1 = dist.at<double>(0);
  r.k.k2 = dist.at<double>(1);
  r.k.p1 = dist.at<double>(2);
  r.k.p2 = dist.at<double>(3);
  r.k.k3 = dist.at<double>(4);
  for (int i = 0; i < 9; ++i) r.std[i] = std_intrinsics.at<double>(i);
  // OpenCV's solution in the corner model of our fit (refractive_cost.h: angle-axis pose, the
  // intrinsics block), RMS over all corners.
  const LensT<double> lens = LensOf(r.k);
  double sum_squares = 0, corners = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    double pose[6];
    for (int i = 0; i < 3; ++i) {
      pose[i] = rvecs[v].at<double>(i);
      pose[3 + i] = tvecs[v].at<double>(i);
    }
    for (std::size_t i = 0; i < views[v].image_points.size(); ++i) {
      const Eigen::Vector3d p = CameraFromBoardT(pose, views[v].object_points[i]);
      double u = 0, w = 0;
      PixelFromUndistortedT(lens, p.x() / p.z(), p.y() / p.z(), &u, &w);
      sum_squares += (Eigen::Vector2d(u, w) - views[v].image_points[i]).squaredNorm();
      ++corners;
    }
  }
  r.rms_in_our_model_px = std::sqrt(sum_squares / corners);
  return r;
}

TEST(PinholeCalibration, RecoversABareCameraFromExactCorners) {
  const std::vector<BoardView> views = Views(/*water=*/false, 0.8, 0.0, /*round_to_float=*/false);
  const Calibration c = CalibratePinhole(views, 512, 424, {});
  const Intrinsics truth = Intrinsics::KinectV2();
  EXPECT_NEAR(c.intrinsics.fx_px, truth.fx_px, 1e-6);
  EXPECT_NEAR(c.intrinsics.fy_px, truth.fy_px, 1e-6);
  EXPECT_NEAR(c.intrinsics.cx_px, truth.cx_px, 1e-6);
  EXPECT_NEAR(c.intrinsics.cy_px, truth.cy_px, 1e-6);
  EXPECT_NEAR(c.intrinsics.k1, truth.k1, 1e-7);
  EXPECT_NEAR(c.intrinsics.k2, truth.k2, 1e-6);
  EXPECT_NEAR(c.intrinsics.p1, truth.p1, 1e-8);
  EXPECT_NEAR(c.intrinsics.p2, truth.p2, 1e-8);
  EXPECT_NEAR(c.intrinsics.k3, truth.k3, 1e-5);
  EXPECT_LT(c.rms_px, 1e-6);
  ASSERT_EQ(c.images.size(), views.size());
  for (const CalibrationImageReport& im : c.images) EXPECT_LT(im.rms_px, 1e-6) << im.name;
}

TEST(PinholeCalibration, AgreesWithOpenCvFarBelowTheStandardDeviations) {
  // Under water at 0.5 m (the thesis's calibration: the pinhole absorbs the refraction, with a
  // misfit of ~0.1 px) and in air with 0.1 px corner noise.
  for (const bool water : {true, false}) {
    const std::vector<BoardView> views = Views(water, water ? 0.5 : 0.8, water ? 0.0 : 0.1);
    const Calibration c = CalibratePinhole(views, 512, 424, {});
    const OpenCvResult cv = CalibrateWithOpenCv(views, 512, 424);
    std::size_t corners = 0;
    for (const BoardView& v : views) corners += v.image_points.size();
    // OpenCV 4.6 divides the residual sum by N - p for N corners and p parameters; we (and
    // OpenCV from 4.7) by the 2 N - p residual degrees of freedom.
    const double p = 9 + 6.0 * static_cast<double>(views.size());
    const double n = static_cast<double>(corners);
    const double denominator_ratio = std::sqrt((n - p) / (2 * n - p));
    std::printf("%s: parameter, ours - OpenCV, in units of our std, our std / OpenCV's\n",
                water ? "under water, exact corners, 0.5 m" : "in air, 0.1 px noise, 0.8 m");
    for (int i = 0; i < 9; ++i) {
      const double sd = c.std.at(kKeys[i]);
      const double d = Coefficient(c.intrinsics, i) - Coefficient(cv.k, i);
      std::printf("  %s %+.3e (%+.2e std) %.6f\n", kKeys[i], d, d / sd, sd / cv.std[i]);
      EXPECT_LT(std::abs(d), 1e-2 * sd) << kKeys[i];
      const double ratio = sd / cv.std[i];
      EXPECT_TRUE(std::abs(ratio - 1) < 1e-3 || std::abs(ratio - denominator_ratio) < 1e-3)
          << kKeys[i] << " " << ratio << " " << denominator_ratio;
    }
    std::printf("  rms_px %.9f, OpenCV %.9f (%.9f in our model)\n", c.rms_px, cv.rms_px,
                cv.rms_in_our_model_px);
    EXPECT_NEAR(c.rms_px, cv.rms_px, 1e-6 * cv.rms_px);
    // The same minimum, or a lower one. (OpenCV's own projection differs from the model in the
    // eighth digit of the RMS, so the comparison is in the model's terms.)
    EXPECT_LE(c.rms_px, cv.rms_in_our_model_px * (1 + 1e-12));
  }
}

bool SameBits(const Calibration& a, const Calibration& b) {
  auto bits = [](const Calibration& c) {
    std::vector<double> v;
    for (int i = 0; i < 9; ++i) v.push_back(Coefficient(c.intrinsics, i));
    for (const auto& [k, s] : c.std) v.push_back(s);
    v.push_back(c.rms_px);
    for (const CalibrationImageReport& im : c.images) v.push_back(im.rms_px);
    return v;
  };
  const std::vector<double> x = bits(a), y = bits(b);
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}

TEST(PinholeCalibration, IsAFunctionOfTheViewsAlone) {
  // The same views give the same bits in every call: one after another, and from two threads
  // at once.
  const std::vector<BoardView> views = Views(/*water=*/true, 0.5, 0.05);
  const Calibration first = CalibratePinhole(views, 512, 424, {});
  EXPECT_TRUE(SameBits(first, CalibratePinhole(views, 512, 424, {})));
  Calibration a, b;
  std::thread ta([&] { a = CalibratePinhole(views, 512, 424, {}); });
  std::thread tb([&] { b = CalibratePinhole(views, 512, 424, {}); });
  ta.join();
  tb.join();
  EXPECT_TRUE(SameBits(first, a));
  EXPECT_TRUE(SameBits(first, b));
}

TEST(PinholeCalibration, FixedCoefficientsStayZeroWithZeroStd) {
  const std::vector<BoardView> views = Views(/*water=*/false, 0.8, 0.1);
  PinholeCalibrationOptions o;
  o.fix_k3 = true;
  o.zero_tangential = true;
  const Calibration c = CalibratePinhole(views, 512, 424, o);
  EXPECT_EQ(c.intrinsics.k3, 0.0);
  EXPECT_EQ(c.intrinsics.p1, 0.0);
  EXPECT_EQ(c.intrinsics.p2, 0.0);
  EXPECT_EQ(c.std.at("k3"), 0.0);
  EXPECT_EQ(c.std.at("p1"), 0.0);
  EXPECT_GT(c.std.at("k1"), 0.0);
  EXPECT_NEAR(c.intrinsics.fx_px, Intrinsics::KinectV2().fx_px, 1.0);
}

TEST(PinholeCalibration, TooFewViewsIsBadInput) {
  std::vector<BoardView> views = Views(/*water=*/false, 0.8, 0.0);
  views.resize(2);
  EXPECT_THROW(CalibratePinhole(views, 512, 424, {}), InputError);
}

}  // namespace
}  // namespace aquatof
