#pragma once
// The Kinect v2 IR camera: a pinhole with Brown-Conrady lens distortion (OpenCV's model and
// coefficient order), and the conversion between what the device reports (Z) and the one-way
// optical path it measured (physics.md sections 1 and 3).
#include <Eigen/Core>
#include <cmath>

namespace aquatof {

struct Intrinsics {
  int width_px = 512;
  int height_px = 424;
  double fx_px = 365.4;  // focal lengths, pixels
  double fy_px = 365.4;
  double cx_px = 260.4;  // principal point, pixels (integer pixel indices are pixel centres)
  double cy_px = 205.1;
  double k1 = 0.0956;  // radial
  double k2 = -0.2771;
  double p1 = 0.0;  // tangential
  double p2 = 0.0;
  double k3 = 0.0975;

  // Defaults of a real Kinect v2 unit (the values design.md lists; libfreenect2 reports
  // factory values of the same magnitude, fx ~365.5, k1 ~0.09, k2 ~-0.27, k3 ~0.095).
  static Intrinsics KinectV2() { return Intrinsics{}; }

  // Throws InputError naming the field if a value is out of its allowed range.
  void Check() const;
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

// Distorted normalised coordinate of a pixel position: ((u - cx)/fx, (v - cy)/fy).
inline Eigen::Vector2d DistortedFromPixel(const Intrinsics& k, double u, double v) {
  return {(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px};
}
inline Eigen::Vector2d PixelFromDistorted(const Intrinsics& k, const Eigen::Vector2d& xd) {
  return {k.fx_px * xd.x() + k.cx_px, k.fy_px * xd.y() + k.cy_px};
}

// Brown-Conrady forward model: undistorted normalised (x, y) -> distorted normalised.
// Templated so that Ceres Jets pass through (calibration).
template <typename T>
void DistortNormalized(const Intrinsics& k, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (T(k.k1) + r2 * (T(k.k2) + r2 * T(k.k3)));
  *xd = x * radial + T(2 * k.p1) * x * y + T(k.p2) * (r2 + T(2) * x * x);
  *yd = y * radial + T(k.p1) * (r2 + T(2) * y * y) + T(2 * k.p2) * x * y;
}

inline Eigen::Vector2d Distort(const Intrinsics& k, const Eigen::Vector2d& xu) {
  Eigen::Vector2d xd;
  DistortNormalized(k, xu.x(), xu.y(), &xd.x(), &xd.y());
  return xd;
}

struct UndistortResult {
  Eigen::Vector2d xu = Eigen::Vector2d::Zero();
  bool converged = false;
  double residual = 0;  // |Distort(xu) - xd| in normalised units
};

// Inverse of Distort by Newton's method with the analytic Jacobian, to 1e-14 in normalised
// coordinates (~4e-12 px). Converges for the whole Kinect v2 image with its default model.
UndistortResult Undistort(const Intrinsics& k, const Eigen::Vector2d& xd);

// Unit ray direction in AIR (camera frame, +z forward) for an undistorted normalised coordinate.
inline Eigen::Vector3d RayFromUndistorted(const Eigen::Vector2d& xu) {
  return Eigen::Vector3d(xu.x(), xu.y(), 1.0).normalized();
}

// What the device reports is Z, not range: Z = L / sqrt(xu^2 + yu^2 + 1), where L is the one-way
// optical path it measured and (xu, yu) the undistorted normalised direction of that pixel in
// air (physics.md section 3). These two helpers are the only place that conversion exists.
inline double ReportedZFromPath(double path_m, const Eigen::Vector2d& xu) {
  return path_m / std::sqrt(xu.squaredNorm() + 1.0);
}
inline double PathFromReportedZ(double z_m, const Eigen::Vector2d& xu) {
  return z_m * std::sqrt(xu.squaredNorm() + 1.0);
}

}  // namespace aquatof
