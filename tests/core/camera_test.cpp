// The lens model against OpenCV (an independent implementation of the same Brown-Conrady model).
#include "aquatof/core/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

namespace aquatof {
namespace {

TEST(Camera, UndistortInvertsDistortOverTheWholeImage) {
  // Oracle: the forward model itself; Distort(Undistort(x)) == x to 1e-12 for every pixel corner.
  const Intrinsics k = Intrinsics::KinectV2();
  double worst = 0;
  for (double v = -0.5; v <= k.height_px - 0.5; v += 0.5)
    for (double u = -0.5; u <= k.width_px - 0.5; u += 0.5) {
      const Eigen::Vector2d xd = DistortedFromPixel(k, u, v);
      const UndistortResult r = Undistort(k, xd);
      ASSERT_TRUE(r.converged) << u << "," << v;
      worst = std::max(worst, (Distort(k, r.xu) - xd).norm());
    }
  EXPECT_LT(worst, 1e-12);
}

TEST(Camera, UndistortAgreesWithOpenCv) {
  // Oracle: cv::undistortPoints with a tight iteration criterion (OpenCV's own solver).
  Intrinsics k = Intrinsics::KinectV2();
  k.p1 = 0.002;
  k.p2 = -0.001;
  const cv::Matx33d cam(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Vec<double, 5> dist(k.k1, k.k2, k.p1, k.p2, k.k3);
  std::vector<cv::Point2d> px, und;
  for (int v = 0; v < k.height_px; v += 13)
    for (int u = 0; u < k.width_px; u += 17) px.emplace_back(u, v);
  cv::undistortPoints(
      px, und, cam, dist, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  for (std::size_t i = 0; i < px.size(); ++i) {
    const UndistortResult r = Undistort(k, DistortedFromPixel(k, px[i].x, px[i].y));
    EXPECT_NEAR(r.xu.x(), und[i].x, 1e-8);
    EXPECT_NEAR(r.xu.y(), und[i].y, 1e-8);
  }
}

TEST(Camera, ReportedZAndPathAreInverse) {
  // Oracle: Z = L cos(angle to the axis) for the ray direction (xu, yu, 1).
  const Eigen::Vector2d xu(0.3, -0.2);
  const double l = 1.7;
  const double z = ReportedZFromPath(l, xu);
  EXPECT_NEAR(z, l * RayFromUndistorted(xu).z(), 1e-15);
  EXPECT_NEAR(PathFromReportedZ(z, xu), l, 1e-15);
}

}  // namespace
}  // namespace aquatof
