// LensFoldInImage (core/lens_check.h). Oracle, for a radial lens (p1 = p2 = 0, fx = fy): the
// distorted radius rd(r) = r (1 + k1 r^2 + k2 r^4 + k3 r^6) folds where drd/dr = 0; the closed
// form's root (bisection here, on the polynomial) gives the fold's distorted radius, so the
// pixel returned lies fx * rd(r_fold) from the principal point, within the march's step (1e-3
// in r, where drd/dr ~ 0: a change of rd far below 1e-3).
#include "aquatof/core/lens_check.h"

#include <gtest/gtest.h>

#include <cmath>

namespace aquatof {
namespace {

double Rd(const Intrinsics& k, double r) {
  const double r2 = r * r;
  return r * (1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3)));
}
double DRd(const Intrinsics& k, double r) {
  const double r2 = r * r;
  return 1 + r2 * (3 * k.k1 + r2 * (5 * k.k2 + r2 * 7 * k.k3));
}

TEST(LensCheck, TheKinectLensIsOneToOneOverItsImage) {
  // The default model: drd/dr > 0 up to beyond the image corner (r = 1.2: 0.58).
  const Intrinsics k = Intrinsics::KinectV2();
  for (double r = 0; r < 1.2; r += 0.01) ASSERT_GT(DRd(k, r), 0) << r;
  EXPECT_FALSE(LensFoldInImage(k).has_value());
  Intrinsics none = k;
  none.k1 = none.k2 = none.k3 = 0;
  EXPECT_FALSE(LensFoldInImage(none).has_value());
}

TEST(LensCheck, AFoldInsideTheImageIsFoundAtItsRadius) {
  // An in-air calibration from boards that never reached the image corners (k3 -0.22 where the
  // lens has +0.0975): it folds at rd = 0.767 (280 px), inside the corners (up to 334 px).
  Intrinsics k = Intrinsics::KinectV2();
  k.k1 = 0.0865;
  k.k2 = -0.1763;
  k.k3 = -0.2197;
  double lo = 0.5, hi = 1.2;
  ASSERT_GT(DRd(k, lo), 0);
  ASSERT_LT(DRd(k, hi), 0);
  for (int i = 0; i < 60; ++i) (DRd(k, 0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  const double fold_rd = Rd(k, lo);
  const std::optional<Eigen::Vector2d> fold = LensFoldInImage(k);
  ASSERT_TRUE(fold.has_value());
  const double radius = (*fold - Eigen::Vector2d(k.cx_px, k.cy_px)).norm() / k.fx_px;
  EXPECT_NEAR(radius, fold_rd, 1e-5);
  EXPECT_GE(fold->x(), -0.5);
  EXPECT_LE(fold->x(), k.width_px - 0.5);
  EXPECT_GE(fold->y(), -0.5);
  EXPECT_LE(fold->y(), k.height_px - 0.5);
  std::printf("fold at pixel (%.1f, %.1f), rd %.4f (closed form %.4f)\n", fold->x(), fold->y(),
              radius, fold_rd);
  // The same lens in a smaller image (the fold beyond its corners) is one-to-one over it.
  Intrinsics small = k;
  small.width_px = 320;
  small.height_px = 260;
  small.cx_px = 160;
  small.cy_px = 130;
  ASSERT_LT(std::hypot(160.0, 130.0) / k.fx_px, fold_rd);
  EXPECT_FALSE(LensFoldInImage(small).has_value());
}

TEST(LensCheck, AStrongBarrelLensFoldsBeforeTheImageEdge) {
  // rd = r (1 - 2 r^2) peaks at r = 1/sqrt(6), rd = 0.272, short of the 512 x 424 image's edges
  // (0.57 px-normalised at the nearest): no pixel beyond 100 px from the centre undistorts.
  Intrinsics k = Intrinsics::KinectV2();
  k.k1 = -2.0;
  k.k2 = 0;
  k.k3 = 0;
  EXPECT_TRUE(LensFoldInImage(k).has_value());
}

}  // namespace
}  // namespace aquatof
