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

LensT<double> LensOf(const Intrinsics& k) {
  return {k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.k1, k.k2, k.p1, k.p2, k.k3};
}

CameraOpticsT<double> CameraOpticsOf(const Intrinsics& k) {
  return {LensOf(k), k.width_px - 0.5, k.height_px - 0.5};
}

std::array<double, kIntrinsicsBlockSize> IntrinsicsBlock(const Intrinsics& k) {
  return {k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.k1, k.k2, k.p1, k.p2, k.k3};
}

Intrinsics IntrinsicsFromBlock(const double* b, const Intrinsics& like) {
  Intrinsics k = like;
  k.fx_px = b[0];
  k.fy_px = b[1];
  k.cx_px = b[2];
  k.cy_px = b[3];
  k.k1 = b[4];
  k.k2 = b[5];
  k.p1 = b[6];
  k.p2 = b[7];
  k.k3 = b[8];
  return k;
}

UndistortResult Undistort(const LensT<double>& k, const Eigen::Vector2d& xd) {
  UndistortResult r;
  Eigen::Vector2d x = xd;  // the distorted point is a good start for moderate distortion
  for (int it = 0; it < 50; ++it) {
    Eigen::Vector2d f;
    DistortT(k, x.x(), x.y(), &f.x(), &f.y());
    f -= xd;
    const Eigen::Vector2d step = DistortionJacobianT(k, x.x(), x.y()).partialPivLu().solve(f);
    x -= step;
    if (step.norm() < 1e-15) break;
  }
  Eigen::Vector2d check;
  DistortT(k, x.x(), x.y(), &check.x(), &check.y());
  r.xu = x;
  r.residual = (check - xd).norm();
  r.converged = std::isfinite(r.residual) && r.residual < 1e-12;
  return r;
}

}  // namespace aquatof
