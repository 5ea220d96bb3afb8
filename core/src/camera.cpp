#include "aquatof/core/camera.h"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "aquatof/core/error.h"

namespace aquatof {

void Intrinsics::Check() const {
  auto require = [](bool ok, const char* key, const std::string& what) {
    if (!ok) throw InputError("", 0, key, what);
  };
  require(width_px > 0 && height_px > 0, "sensor.intrinsics", "image size must be positive");
  require(std::isfinite(fx_px) && fx_px > 0, "sensor.intrinsics.fx", "must be > 0 pixels");
  require(std::isfinite(fy_px) && fy_px > 0, "sensor.intrinsics.fy", "must be > 0 pixels");
  require(std::isfinite(cx_px), "sensor.intrinsics.cx", "must be finite");
  require(std::isfinite(cy_px), "sensor.intrinsics.cy", "must be finite");
  for (double c : {k1, k2, p1, p2, k3})
    require(std::isfinite(c), "sensor.intrinsics", "distortion coefficients must be finite");
}

UndistortResult Undistort(const Intrinsics& k, const Eigen::Vector2d& xd) {
  UndistortResult r;
  Eigen::Vector2d x = xd;  // the distorted point is a good start for moderate distortion
  for (int it = 0; it < 50; ++it) {
    const double x0 = x.x(), y0 = x.y();
    const double r2 = x0 * x0 + y0 * y0;
    const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const double dradial_dr2 = k.k1 + r2 * (2.0 * k.k2 + 3.0 * r2 * k.k3);
    Eigen::Vector2d f;
    DistortNormalized(k, x0, y0, &f.x(), &f.y());
    f -= xd;
    Eigen::Matrix2d j;
    j(0, 0) = radial + 2.0 * x0 * x0 * dradial_dr2 + 2.0 * k.p1 * y0 + 6.0 * k.p2 * x0;
    j(0, 1) = 2.0 * x0 * y0 * dradial_dr2 + 2.0 * k.p1 * x0 + 2.0 * k.p2 * y0;
    j(1, 0) = 2.0 * x0 * y0 * dradial_dr2 + 2.0 * k.p1 * x0 + 2.0 * k.p2 * y0;
    j(1, 1) = radial + 2.0 * y0 * y0 * dradial_dr2 + 6.0 * k.p1 * y0 + 2.0 * k.p2 * x0;
    const Eigen::Vector2d step = j.partialPivLu().solve(f);
    x -= step;
    if (step.norm() < 1e-15) break;
  }
  Eigen::Vector2d check = Distort(k, x);
  r.xu = x;
  r.residual = (check - xd).norm();
  r.converged = std::isfinite(r.residual) && r.residual < 1e-12;
  return r;
}

}  // namespace aquatof
