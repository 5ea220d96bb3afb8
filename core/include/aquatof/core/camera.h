#pragma once
// The Kinect v2 IR camera: a pinhole with Brown-Conrady lens distortion (OpenCV's model and
// coefficient order), and the conversion between what the device reports (Z) and the one-way
// optical path it measured (physics.md sections 1 and 3).
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <type_traits>

#include "aquatof/core/number.h"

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

// ---- The lens, once, in every number type (number.h) ----
// The nine coefficients of Intrinsics in the calibrator's parameter-block order: fx, fy, cx, cy
// (px), k1, k2, p1, p2, k3. Double for the camera tables, a Ceres Jet for the calibrator, float
// lanes for fusion's kernels (recon/src/projector_kernels.inc).
inline constexpr int kIntrinsicsBlockSize = 9;
// Their names in that order: the keys of calib.json's "intrinsics" and "std".
inline constexpr std::array<const char*, kIntrinsicsBlockSize> kIntrinsicNames = {
    "fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
template <typename T>
struct LensT {
  T fx, fy, cx, cy, k1, k2, p1, p2, k3;
};
LensT<double> LensOf(const Intrinsics& k);
std::array<double, kIntrinsicsBlockSize> IntrinsicsBlock(const Intrinsics& k);
// The image size (which the block does not hold) comes from `like`.
Intrinsics IntrinsicsFromBlock(const double* block, const Intrinsics& like);
template <typename T>
LensT<T> LensFromBlock(const T* b) {
  return {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8]};
}
// Member by member (through the double value): to float or float lanes for the kernels, or the
// double value of a Jet lens.
template <typename To, typename From>
LensT<To> LensCast(const LensT<From>& k) {
  const auto c = [](const From& x) { return static_cast<To>(Value(x)); };
  return {c(k.fx), c(k.fy), c(k.cx), c(k.cy), c(k.k1), c(k.k2), c(k.p1), c(k.p2), c(k.k3)};
}

// The templates fusion's lanes run take the coefficients' number type C apart from the values'
// T: float constants beside float lanes, broadcast where they are used (C = T everywhere else).

// Brown-Conrady forward model: undistorted normalised (x, y) -> distorted normalised.
template <typename C, typename T>
void DistortT(const LensT<C>& k, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  *xd = x * radial + C(2) * k.p1 * x * y + k.p2 * (r2 + T(2) * x * x);
  *yd = y * radial + k.p1 * (r2 + T(2) * y * y) + C(2) * k.p2 * x * y;
}
// Its Jacobian d(xd, yd) / d(x, y) (what Undistort's Newton steps solve with).
template <typename T>
Eigen::Matrix<T, 2, 2> DistortionJacobianT(const LensT<T>& k, const T& x, const T& y) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  const T dradial_dr2 = k.k1 + r2 * (T(2) * k.k2 + T(3) * r2 * k.k3);
  Eigen::Matrix<T, 2, 2> j;
  j(0, 0) = radial + T(2) * x * x * dradial_dr2 + T(2) * k.p1 * y + T(6) * k.p2 * x;
  j(0, 1) = T(2) * x * y * dradial_dr2 + T(2) * k.p1 * x + T(2) * k.p2 * y;
  j(1, 0) = j(0, 1);
  j(1, 1) = radial + T(2) * y * y * dradial_dr2 + T(6) * k.p1 * y + T(2) * k.p2 * x;
  return j;
}

// Pixel (integer = pixel centre) <-> distorted normalised coordinate.
template <typename C, typename T>
void PixelFromDistortedT(const LensT<C>& k, const T& xd, const T& yd, T* u, T* v) {
  *u = k.fx * xd + k.cx;
  *v = k.fy * yd + k.cy;
}
template <typename T>
void DistortedFromPixelT(const LensT<T>& k, const T& u, const T& v, T* xd, T* yd) {
  *xd = Div(u - k.cx, k.fx);
  *yd = Div(v - k.cy, k.fy);
}
// Undistorted normalised coordinate -> pixel.
template <typename C, typename T>
void PixelFromUndistortedT(const LensT<C>& k, const T& x, const T& y, T* u, T* v) {
  T xd, yd;
  DistortT(k, x, y, &xd, &yd);
  PixelFromDistortedT(k, xd, yd, u, v);
}
// A camera-frame point through the pinhole (no housing) -> pixel.
template <typename C, typename T>
void PinholePixelT(const LensT<C>& k, const T& x, const T& y, const T& z, T* u, T* v) {
  const T inv_z = Div(T(1), z);
  PixelFromUndistortedT(k, x * inv_z, y * inv_z, u, v);
}
// -0.5 <= u < u_end and -0.5 <= v < v_end (u_end = width - 0.5): the image; false for NaN.
template <typename C, typename T>
auto InImageT(const T& u, const T& v, const C& u_end, const C& v_end) {
  return And(And(Ge(u, T(-0.5)), Lt(u, T(u_end))), And(Ge(v, T(-0.5)), Lt(v, T(v_end))));
}

// The lens and the image it falls on, as the projection templates take them.
template <typename T>
struct CameraOpticsT {
  LensT<T> lens;
  T u_end, v_end;  // width - 0.5, height - 0.5 (InImageT)
};
CameraOpticsT<double> CameraOpticsOf(const Intrinsics& k);
template <typename To, typename From>
CameraOpticsT<To> CameraOpticsCast(const CameraOpticsT<From>& c) {
  return {LensCast<To>(c.lens), static_cast<To>(Value(c.u_end)), static_cast<To>(Value(c.v_end))};
}

struct UndistortResult {
  Eigen::Vector2d xu = Eigen::Vector2d::Zero();
  bool converged = false;
  double residual = 0;  // |Distort(xu) - xd| in normalised units
};
// Inverse of DistortT by Newton's method with DistortionJacobianT, to 1e-14 in normalised
// coordinates (~4e-12 px). Converges for the whole Kinect v2 image with its default model.
UndistortResult Undistort(const LensT<double>& k, const Eigen::Vector2d& xd);

// The undistortion in T: solved in double (Undistort), then ONE Newton step in T,
// xu <- xu0 - J^-1 (D(xu0; k) - xd) with the double Jacobian J at xu0: its value is xu0 (the
// residual is zero to rounding) and its derivatives are the implicit function's (the derivative
// of J^-1 multiplies that zero residual). False if the double solve does not converge.
template <typename T>
bool UndistortT(const LensT<T>& k, const T& xd, const T& yd, T* xu, T* yu) {
  const LensT<double> kd = LensCast<double>(k);
  const UndistortResult und = Undistort(kd, Eigen::Vector2d(Value(xd), Value(yd)));
  if (!und.converged) return false;
  const double x0 = und.xu.x(), y0 = und.xu.y();
  const Eigen::Matrix2d jinv = DistortionJacobianT(kd, x0, y0).inverse();
  const T tx0 = T(x0), ty0 = T(y0);
  T dx0, dy0;
  DistortT(k, tx0, ty0, &dx0, &dy0);
  const T ex = dx0 - xd, ey = dy0 - yd;
  *xu = tx0 - (T(jinv(0, 0)) * ex + T(jinv(0, 1)) * ey);
  *yu = ty0 - (T(jinv(1, 0)) * ex + T(jinv(1, 1)) * ey);
  return true;
}

// Unit ray direction in AIR (camera frame, +z forward) of an undistorted normalised coordinate.
template <typename T>
Eigen::Matrix<T, 3, 1> RayFromUndistortedT(const T& x, const T& y) {
  const T norm = Sqrt(x * x + y * y + T(1));
  return {Div(x, norm), Div(y, norm), Div(T(1), norm)};
}

// What the device reports is Z, not range: Z = L / sqrt(xu^2 + yu^2 + 1), where L is the one-way
// optical path it measured and (xu, yu) the undistorted normalised direction of that pixel in
// air (physics.md section 3). These two are the only place that conversion exists.
template <typename T>
T PathFromReportedZT(const T& z_m, const T& xu, const T& yu) {
  return z_m * Sqrt(xu * xu + yu * yu + T(1));
}
template <typename T>
T ReportedZFromPathT(const T& path_m, const T& xu, const T& yu) {
  return Div(path_m, Sqrt(xu * xu + yu * yu + T(1)));
}

// ---- The same in double, on Intrinsics and Eigen vectors ----
inline Eigen::Vector2d DistortedFromPixel(const Intrinsics& k, double u, double v) {
  Eigen::Vector2d xd;
  DistortedFromPixelT(LensOf(k), u, v, &xd.x(), &xd.y());
  return xd;
}
inline Eigen::Vector2d PixelFromDistorted(const Intrinsics& k, const Eigen::Vector2d& xd) {
  Eigen::Vector2d px;
  PixelFromDistortedT(LensOf(k), xd.x(), xd.y(), &px.x(), &px.y());
  return px;
}
inline Eigen::Vector2d Distort(const Intrinsics& k, const Eigen::Vector2d& xu) {
  Eigen::Vector2d xd;
  DistortT(LensOf(k), xu.x(), xu.y(), &xd.x(), &xd.y());
  return xd;
}
inline UndistortResult Undistort(const Intrinsics& k, const Eigen::Vector2d& xd) {
  return Undistort(LensOf(k), xd);
}
inline Eigen::Vector3d RayFromUndistorted(const Eigen::Vector2d& xu) {
  return RayFromUndistortedT(xu.x(), xu.y());
}
inline double ReportedZFromPath(double path_m, const Eigen::Vector2d& xu) {
  return ReportedZFromPathT(path_m, xu.x(), xu.y());
}
inline double PathFromReportedZ(double z_m, const Eigen::Vector2d& xu) {
  return PathFromReportedZT(z_m, xu.x(), xu.y());
}

}  // namespace aquatof
