#include "aquatof/recon/projective_model.h"

#include <cmath>

#include "aquatof/core/error.h"
#include "projectors.h"

namespace aquatof {

void ProjectiveModel::ProjectBatch(const float* px, const float* py, const float* pz,
                                   ProjectionBatch* out) const {
  for (int k = 0; k < ProjectionBatch::kSize; ++k)
    out->ok[k] =
        Project(Eigen::Vector3f(px[k], py[k], pz[k]), &out->u[k], &out->v[k], &out->distance[k]);
}

PinholeModel::PinholeModel(const Intrinsics& intrinsics)
    : intrinsics_(intrinsics),
      optics_(CameraOpticsOf(intrinsics)),
      float_optics_(CameraOpticsCast<float>(optics_)) {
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
  double pu = 0, pv = 0, d = 0;
  if (!fusion_detail::ProjectPinholeT(optics_, static_cast<double>(p.x()),
                                      static_cast<double>(p.y()), static_cast<double>(p.z()), &pu,
                                      &pv, &d))
    return false;
  *u = static_cast<float>(pu);
  *v = static_cast<float>(pv);
  *distance = static_cast<float>(d);
  return true;
}

void PinholeModel::ProjectBatch(const float* px, const float* py, const float* pz,
                                ProjectionBatch* out) const {
  fusion_detail::ProjectPinhole(float_optics_, px, py, pz, out);
}

}  // namespace aquatof
