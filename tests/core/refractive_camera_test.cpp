// The exact inverse and forward projection of the refractive camera over the whole image.
#include "aquatof/core/refractive_camera.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <sstream>
#include <string>

#include "common/housing_util.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

FlatPort UnderWater(Eigen::Vector2d tilt = Eigen::Vector2d::Zero()) {
  return FlatPort(testing::WaterHousing(0.002, 0.003, tilt));
}

void CheckRoundTrip(const RefractiveCamera& cam) {
  // Oracle: forward model then inverse. A point at water distance s along each pixel's ray has
  // one-way path L and reported Z = L z_per_path; the inverse must return it (issue: < 1e-6 m),
  // and projecting it must return the pixel.
  double worst_point = 0, worst_pixel = 0, worst_affine = 0;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      const auto& ray = cam.Pixel(u, v);
      ASSERT_EQ(ray.trace.status, RayStatus::kOk);
      for (double s : {0.05, 0.6, 3.0}) {
        const Eigen::Vector3d p = ray.trace.exit_point + s * ray.trace.direction_out;
        const double z = cam.port().PathAtOutsideLength(ray.trace, s) * ray.z_per_path;
        Eigen::Vector3d q;
        ASSERT_TRUE(cam.PointFromReportedZ(u, v, z, &q));
        worst_point = std::max(worst_point, (q - p).norm());
        const RefractiveCamera::AffineRay a = cam.InverseAffine(u, v);
        worst_affine = std::max(worst_affine, (a.origin + z * a.slope - p).norm());
        if (s == 0.6 && (u % 7 == 0) && (v % 7 == 0)) {
          const RefractiveCamera::Projection pr = cam.Project(p);
          ASSERT_EQ(pr.status, RayStatus::kOk);
          worst_pixel = std::max(worst_pixel, (pr.pixel - Eigen::Vector2d(u, v)).norm());
          EXPECT_NEAR(pr.reported_z_m, z, 1e-9);
        }
      }
    }
  EXPECT_LT(worst_point, 1e-6);
  EXPECT_LT(worst_affine, 1e-6);
  EXPECT_LT(worst_pixel, 1e-6);
}

TEST(RefractiveCamera, InverseRoundTripUnderWater) {
  CheckRoundTrip(RefractiveCamera(Intrinsics::KinectV2(), UnderWater()));
}

TEST(RefractiveCamera, InverseRoundTripTiltedPortWithTangentialDistortion) {
  Intrinsics k = Intrinsics::KinectV2();
  k.p1 = 0.001;
  k.p2 = -0.0015;
  CheckRoundTrip(RefractiveCamera(k, UnderWater(Eigen::Vector2d(0.03, -0.02))));
}

TEST(RefractiveCamera, UndistortedAtMatchesExactValuesBetweenLatticeNodes) {
  // Oracle: Newton undistortion at arbitrary sub-pixel positions (the table is bilinear).
  const RefractiveCamera cam(Intrinsics::KinectV2(), UnderWater());
  const Intrinsics& k = cam.intrinsics();
  double worst = 0;
  for (double v = -0.5; v < k.height_px - 0.5; v += 3.37)
    for (double u = -0.5; u < k.width_px - 0.5; u += 2.91) {
      const Eigen::Vector2d exact = Undistort(k, DistortedFromPixel(k, u, v)).xu;
      worst = std::max(worst, (cam.UndistortedAt(u, v) - exact).norm());
    }
  // Oracle tolerance: bilinear error h^2/8 |f''| with h = half a pixel: ~2e-6 normalised (7e-4
  // px) at the corners; sample positions are random within a pixel anyway.
  EXPECT_LT(worst, 2e-6);
}

TEST(RefractiveCamera, SampleRayMatchesTheExactTrace) {
  // Oracle: the exact trace of the undistorted sub-pixel direction through the port. The
  // first-order model must agree to 1e-6 rad in direction, 1e-7 m at the exit point and in path,
  // over the whole image, including pixels the housing frame cuts (traced exactly).
  Housing o = UnderWater().options();
  o.window_width_m = 0.0024;  // with the 2 mm gap this cuts the image edges
  o.window_height_m = 0.0018;
  const RefractiveCamera cam(Intrinsics::KinectV2(), FlatPort(o));
  double worst_dir = 0, worst_exit = 0, worst_path = 0;
  int cut = 0;
  for (int v = 0; v < cam.height(); v += 3)
    for (int u = 0; u < cam.width(); u += 3)
      for (const auto& [du, dv] :
           {std::pair{0.49, -0.49}, std::pair{-0.3, 0.2}, std::pair{0.0, 0.45}}) {
        RefractiveCamera::SampleRay s;
        cam.TraceSample(u, v, du, dv, &s);
        const FlatPort::Trace t =
            cam.port().TraceFromCamera(RayFromUndistorted(cam.UndistortedAt(u + du, v + dv)));
        ASSERT_EQ(s.status, t.status) << u << "," << v;
        if (t.status != RayStatus::kOk) {
          ++cut;
          continue;
        }
        worst_dir = std::max(worst_dir, (s.direction_out - t.direction_out).norm());
        worst_exit = std::max(worst_exit, (s.exit_point - t.exit_point).norm());
        worst_path =
            std::max(worst_path, std::abs(s.group_path_to_exit_m - t.group_path_to_exit_m));
      }
  EXPECT_GT(cut, 0);
  EXPECT_LT(worst_dir, 1e-6);
  EXPECT_LT(worst_exit, 1e-7);
  EXPECT_LT(worst_path, 1e-7);
}

TEST(RefractiveCamera, BareCameraInAirIsAPinhole) {
  // Oracle: without a housing in air, the inverse is the pinhole back-projection Z * (xu, yu, 1).
  const RefractiveCamera cam(Intrinsics::KinectV2(), FlatPort::Bare(MediumOptics{}));
  for (int v = 0; v < cam.height(); v += 53)
    for (int u = 0; u < cam.width(); u += 61) {
      Eigen::Vector3d p;
      ASSERT_TRUE(cam.PointFromReportedZ(u, v, 1.234, &p));
      const Eigen::Vector2d xu = cam.Pixel(u, v).xu;
      EXPECT_LT((p - 1.234 * Eigen::Vector3d(xu.x(), xu.y(), 1.0)).norm(), 1e-12);
    }
}

TEST(RefractiveCamera, ALensThatCannotBeInvertedIsNamedAtItsFirstPixelOnAnyThreadCount) {
  // Oracle: a serial scan of the half-pixel lattice in row-major order with core's own
  // Undistort: the message names its first point that does not converge, on 1 and 2 threads.
  Intrinsics k = Intrinsics::KinectV2();
  k.k1 = -2.0;  // barrel so strong that the corners have no preimage
  std::string expected;
  for (int j = 0; j < 2 * k.height_px + 1 && expected.empty(); ++j)
    for (int i = 0; i < 2 * k.width_px + 1; ++i) {
      const double u = 0.5 * i - 0.5, v = 0.5 * j - 0.5;
      if (!Undistort(k, DistortedFromPixel(k, u, v)).converged) {
        std::ostringstream s;
        s << "pixel (" << u << ", " << v << ")";
        expected = s.str();
        break;
      }
    }
  ASSERT_FALSE(expected.empty()) << "the lens inverts everywhere: no failure to name";
  for (const int threads : {1, 2}) {
    tbb::task_arena arena(threads);
    const std::string message = testing::ErrorOf([&] {
      arena.execute(
          [&] { RefractiveCamera camera(k, FlatPort(testing::WaterHousing(0.002, 0.003))); });
    });
    EXPECT_NE(message.find(expected), std::string::npos) << threads << " thread(s): " << message;
  }
}

}  // namespace
}  // namespace aquatof
