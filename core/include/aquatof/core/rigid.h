#pragma once
// One rigid transform type (conventions.md section 2).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace aquatof {

// Rigid3 maps points of frame src into frame dst:  p_dst = rotation * p_src + translation.
// Name instances dst_from_src (e.g. world_from_camera). The quaternion is Eigen's, which
// STORES (x, y, z, w); at every text boundary we say the order (TUM lines are qx qy qz qw).
struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Rigid3 operator*(const Rigid3& other) const {
    return {rotation * other.rotation, rotation * other.translation + translation};
  }
  Rigid3 Inverse() const {
    const Eigen::Quaterniond inv = rotation.conjugate();
    return {inv, -(inv * translation)};
  }
  Eigen::Matrix4d Matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation.toRotationMatrix();
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
};

// R = Rz * Ry * Rx for rotation_deg = [rx, ry, rz] (rotations about the fixed axes x, then y,
// then z), as the scene file defines. Angles in radians here; degrees exist only in configs.
Eigen::Matrix3d RotationFromXyzFixed(const Eigen::Vector3d& angles_rad);

// Spherical linear interpolation of rotation and linear interpolation of translation.
Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double t);

}  // namespace aquatof
