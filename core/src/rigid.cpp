#include "aquatof/core/rigid.h"

namespace aquatof {

Eigen::Matrix3d RotationFromXyzFixed(const Eigen::Vector3d& a) {
  return (Eigen::AngleAxisd(a.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(a.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double t) {
  return {a.rotation.slerp(t, b.rotation), (1.0 - t) * a.translation + t * b.translation};
}

}  // namespace aquatof
