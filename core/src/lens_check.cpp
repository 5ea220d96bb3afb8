#include "aquatof/core/lens_check.h"

#include <Eigen/LU>
#include <cmath>

namespace aquatof {

std::optional<Eigen::Vector2d> LensFoldInImage(const Intrinsics& k) {
  const LensT<double> lens = LensOf(k);
  constexpr int kRays = 720;
  constexpr double kStep = 1e-3, kMaxRadius = 5.0;
  const double u_end = k.width_px - 0.5, v_end = k.height_px - 0.5;
  for (int a = 0; a < kRays; ++a) {
    const double angle = 2.0 * M_PI * a / kRays;
    const double cx = std::cos(angle), cy = std::sin(angle);
    Eigen::Vector2d px(k.cx_px, k.cy_px);
    bool left = false;
    for (double r = 0; r <= kMaxRadius; r += kStep) {
      const double x = r * cx, y = r * cy;
      double xd = 0, yd = 0;
      DistortT(lens, x, y, &xd, &yd);
      PixelFromDistortedT(lens, xd, yd, &px.x(), &px.y());
      if (!(px.x() >= -0.5 && px.x() <= u_end && px.y() >= -0.5 && px.y() <= v_end)) {
        left = true;
        break;
      }
      if (!(DistortionJacobianT(lens, x, y).determinant() > 0)) return px;
    }
    if (!left) return px;
  }
  return std::nullopt;
}

}  // namespace aquatof
