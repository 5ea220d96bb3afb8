#include "aquatof/recon/projective_model.h"

#include <cmath>

#include "aquatof/core/error.h"

namespace aquatof {

PinholeModel::PinholeModel(const Intrinsics& intrinsics) : intrinsics_(intrinsics) {
  intrinsics_.Check();
  rays_.resize(static_cast<std::size_t>(intrinsics_.width_px) * intrinsics_.height_px);
  for (int v = 0; v < intrinsics_.height_px; ++v)
    for (int u = 0; u < intrinsics_.width_px; ++u) {
      const UndistortResult r = Undistort(intrinsics_, DistortedFromPixel(intrinsics_, u, v));
      MeasurementRay& ray = rays_[static_cast<std::size_t>(v) * intrinsics_.width_px + u];
      ray.valid = r.converged;
      ray.direction = RayFromUndistorted(r.xu).cast<float>();
    }
}

bool PinholeModel::Project(const Eigen::Vector3f& p, float* u, float* v, float* distance) const {
  if (!(p.z() > 1e-6f)) return false;
  const double x = static_cast<double>(p.x()) / static_cast<double>(p.z());
  const double y = static_cast<double>(p.y()) / static_cast<double>(p.z());
  double xd = 0, yd = 0;
  DistortNormalized(intrinsics_, x, y, &xd, &yd);
  const double pu = intrinsics_.fx_px * xd + intrinsics_.cx_px;
  const double pv = intrinsics_.fy_px * yd + intrinsics_.cy_px;
  if (!(pu >= -0.5 && pu < intrinsics_.width_px - 0.5 && pv >= -0.5 &&
        pv < intrinsics_.height_px - 0.5))
    return false;
  *u = static_cast<float>(pu);
  *v = static_cast<float>(pv);
  *distance = p.norm();
  return true;
}

}  // namespace aquatof
