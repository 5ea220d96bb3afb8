#pragma once
// The residual model of the refractive calibration (issue 5) as Ceres cost functors: a detected
// board corner through the exact forward projection of core/ (port.h's ConnectFromCameraT), a
// ToF range sample through the exact inverse (the same optics as RefractiveCamera's
// PointFromReportedZ), and scalar priors. Public so that tests and benchmarks can evaluate them.
//
// Parameter blocks (shared by every functor, in this order where used):
//   intrinsics[9]  fx, fy, cx, cy (px), k1, k2, p1, p2, k3: the IN-AIR camera, OpenCV's model
//   tilt[2]        port tilt (tx, ty), rad: normal = Ry(ty) Rx(tx) z (Housing::tilt_rad)
//   air_gap[1]     centre of projection to the inner port face along the normal, m
//   thickness[1]   port thickness, m
//   n_water[1]     phase index of the outside medium, relative to air
//   pose[6]        camera_from_board: angle-axis (rad, Ceres' convention) then translation (m);
//                  p_camera = R(aa) p_board + t
// The port's own indices (phase, group) and the outside medium's group/phase ratio are constants
// of each functor. Residuals are whitened: divided by their standard deviation.
#include <Eigen/Core>
#include <cmath>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>
#include <ceres/rotation.h>
#pragma GCC diagnostic pop

#include "aquatof/core/camera.h"
#include "aquatof/core/port.h"

namespace aquatof {

inline constexpr int kIntrinsicsBlockSize = 9;
inline constexpr int kPoseBlockSize = 6;

// The double value of a scalar or a (nested) Ceres Jet: what core's templated solvers need.
struct ScalarValue {
  double operator()(double x) const { return x; }
  template <typename T, int N>
  double operator()(const ceres::Jet<T, N>& x) const {
    return (*this)(x.a);
  }
};

// Brown-Conrady with the coefficients as T (core's DistortNormalized, camera.h, takes them as
// double; tests/calibration checks the two agree): undistorted normalised (x, y) -> distorted
// normalised, with k the intrinsics block (k[4..8] = k1, k2, p1, p2, k3).
template <typename T>
void DistortT(const T* k, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k[4] + r2 * (k[5] + r2 * k[8]));
  *xd = x * radial + T(2) * k[6] * x * y + k[7] * (r2 + T(2) * x * x);
  *yd = y * radial + k[6] * (r2 + T(2) * y * y) + T(2) * k[7] * x * y;
}

// Pinhole + Brown-Conrady: undistorted normalised (x, y) -> pixel (integer = pixel centre).
template <typename T>
void PixelFromUndistortedT(const T* k, const T& x, const T& y, T* u, T* v) {
  T xd, yd;
  DistortT(k, x, y, &xd, &yd);
  *u = k[0] * xd + k[2];
  *v = k[1] * yd + k[3];
}

// Board point -> camera frame with the pose block.
template <typename T>
Eigen::Matrix<T, 3, 1> CameraFromBoardT(const T* pose, const Eigen::Vector3d& p_board) {
  const T pb[3] = {T(p_board.x()), T(p_board.y()), T(p_board.z())};
  T pc[3];
  ceres::AngleAxisRotatePoint(pose, pb, pc);
  return {pc[0] + pose[3], pc[1] + pose[4], pc[2] + pose[5]};
}

// The exact refractive forward projection of a camera-frame point to a pixel. False if the
// point is not beyond the port (or its air ray does not point forward).
template <typename T>
bool ProjectRefractiveT(const T* intrinsics, const T* tilt, const T& air_gap_m,
                        const T& thickness_m, const T& n_port, const T& n_water,
                        const Eigen::Matrix<T, 3, 1>& p_camera, T* u, T* v) {
  const Eigen::Matrix<T, 3, 1> normal = PortNormalFromTilt(tilt[0], tilt[1]);
  Eigen::Matrix<T, 3, 1> dir;
  if (!ConnectFromCameraT(p_camera, normal, air_gap_m, thickness_m, n_port, n_water, ScalarValue(),
                          &dir))
    return false;
  if (!(ScalarValue()(dir.z()) > 1e-9)) return false;
  PixelFromUndistortedT(intrinsics, dir.x() / dir.z(), dir.y() / dir.z(), u, v);
  return true;
}

// A detected corner: residual = (projected - observed) / sigma_px, 2 values.
struct RefractiveCornerCost {
  RefractiveCornerCost(const Eigen::Vector3d& corner_in_board, const Eigen::Vector2d& observed_px,
                       double sigma_px, double n_port)
      : corner_in_board_(corner_in_board),
        observed_px_(observed_px),
        inv_sigma_(1.0 / sigma_px),
        n_port_(n_port) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* tilt, const T* air_gap, const T* thickness,
                  const T* n_water, const T* pose, T* residual) const {
    T u, v;
    if (!ProjectRefractiveT(intrinsics, tilt, air_gap[0], thickness[0], T(n_port_), n_water[0],
                            CameraFromBoardT(pose, corner_in_board_), &u, &v))
      return false;
    residual[0] = (u - T(observed_px_.x())) * T(inv_sigma_);
    residual[1] = (v - T(observed_px_.y())) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& corner_in_board,
                                     const Eigen::Vector2d& observed_px, double sigma_px,
                                     double n_port) {
    return new ceres::AutoDiffCostFunction<RefractiveCornerCost, 2, kIntrinsicsBlockSize, 2, 1, 1,
                                           1, kPoseBlockSize>(
        new RefractiveCornerCost(corner_in_board, observed_px, sigma_px, n_port));
  }

 private:
  Eigen::Vector3d corner_in_board_;
  Eigen::Vector2d observed_px_;
  double inv_sigma_;
  double n_port_;
};

// The exact inverse model in T: the camera-frame point a pixel position sees when the device
// reports Z (RefractiveCamera::PointFromReportedZ: the one-way group path L = Z sqrt(xu^2 + 1),
// the point where the refracted ray's group path is L). The undistortion is solved in double
// (core's Undistort) and refined by one Newton step in T, like the air-angle sine.
struct RefractiveInverseConstants {
  // The housing's indices the inverse holds constant, relative to air: the nominal Housing's
  // (media.h's at the data's conditions), set by the caller.
  double n_port_phase = 0;
  double n_port_group = 0;
  double water_group_per_phase = 0;  // n_group / n_phase of the outside medium
};

template <typename T>
bool PointFromReportedZT(const T* k, const T* tilt, const T& air_gap_m, const T& thickness_m,
                         const T& n_water, const RefractiveInverseConstants& c, double u_px,
                         double v_px, double reported_z_m, Eigen::Matrix<T, 3, 1>* point) {
  using std::sqrt;
  const ScalarValue value;
  // Distorted normalised coordinate (a function of the intrinsics) and its undistortion.
  const T xd = (T(u_px) - k[2]) / k[0], yd = (T(v_px) - k[3]) / k[1];
  Intrinsics kd;
  kd.fx_px = value(k[0]);
  kd.fy_px = value(k[1]);
  kd.cx_px = value(k[2]);
  kd.cy_px = value(k[3]);
  kd.k1 = value(k[4]);
  kd.k2 = value(k[5]);
  kd.p1 = value(k[6]);
  kd.p2 = value(k[7]);
  kd.k3 = value(k[8]);
  const UndistortResult und = Undistort(kd, Eigen::Vector2d(value(xd), value(yd)));
  if (!und.converged) return false;
  // One Newton step xu <- xu0 - J^-1 (D(xu0; k) - xd(k)) with the double Jacobian J of D at xu0
  // (at the root the derivative of J^-1 multiplies a zero residual).
  const double x0 = und.xu.x(), y0 = und.xu.y();
  const double r2d = x0 * x0 + y0 * y0;
  const double rad = 1.0 + r2d * (kd.k1 + r2d * (kd.k2 + r2d * kd.k3));
  const double drad = kd.k1 + r2d * (2.0 * kd.k2 + 3.0 * r2d * kd.k3);  // d radial / d r2
  Eigen::Matrix2d jac;
  jac(0, 0) = rad + 2.0 * x0 * x0 * drad + 2.0 * kd.p1 * y0 + 6.0 * kd.p2 * x0;
  jac(0, 1) = 2.0 * x0 * y0 * drad + 2.0 * kd.p1 * x0 + 2.0 * kd.p2 * y0;
  jac(1, 0) = jac(0, 1);
  jac(1, 1) = rad + 2.0 * y0 * y0 * drad + 6.0 * kd.p1 * y0 + 2.0 * kd.p2 * x0;
  const Eigen::Matrix2d jinv = jac.inverse();
  const T tx0(x0), ty0(y0);
  T dx0, dy0;
  DistortT(k, tx0, ty0, &dx0, &dy0);
  const T ex = dx0 - xd, ey = dy0 - yd;
  const T xu = tx0 - (T(jinv(0, 0)) * ex + T(jinv(0, 1)) * ey);
  const T yu = ty0 - (T(jinv(1, 0)) * ex + T(jinv(1, 1)) * ey);

  // From here on FlatPort's trace (port.h, TraceFromCameraT) and RefractiveCamera's inverse:
  // the one-way group path L = Z sqrt(xu^2 + yu^2 + 1) (camera.h, PathFromReportedZ), the point
  // on the outside ray where the group path is L.
  const T path = T(reported_z_m) * sqrt(xu * xu + yu * yu + T(1));
  Eigen::Matrix<T, 3, 1> d(xu, yu, T(1));
  d /= d.norm();
  LayerTraceT<T> trace;
  if (!TraceFromCameraT(d, PortNormalFromTilt(tilt[0], tilt[1]), air_gap_m, thickness_m,
                        T(c.n_port_phase), T(c.n_port_group), n_water, value, &trace))
    return false;
  const T n_water_group = n_water * T(c.water_group_per_phase);
  *point = trace.exit_point +
           ((path - trace.group_path_to_exit_m) / n_water_group) * trace.direction_out;
  return true;
}

// A ToF sample on the board: residual = signed distance (m) of the inverse-model point of pixel
// (u, v) with reported Z to the board plane of the pose block, / sigma_m. 1 value.
struct RefractiveDepthCost {
  RefractiveDepthCost(double u_px, double v_px, double reported_z_m, double sigma_m,
                      const RefractiveInverseConstants& constants)
      : u_px_(u_px), v_px_(v_px), z_m_(reported_z_m), inv_sigma_(1.0 / sigma_m), c_(constants) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* tilt, const T* air_gap, const T* thickness,
                  const T* n_water, const T* pose, T* residual) const {
    Eigen::Matrix<T, 3, 1> p;
    if (!PointFromReportedZT(intrinsics, tilt, air_gap[0], thickness[0], n_water[0], c_, u_px_,
                             v_px_, z_m_, &p))
      return false;
    // Board plane: normal R(aa) z through the translation.
    const T z_board[3] = {T(0), T(0), T(1)};
    T n[3];
    ceres::AngleAxisRotatePoint(pose, z_board, n);
    residual[0] = (n[0] * (p.x() - pose[3]) + n[1] * (p.y() - pose[4]) + n[2] * (p.z() - pose[5])) *
                  T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(double u_px, double v_px, double reported_z_m, double sigma_m,
                                     const RefractiveInverseConstants& constants) {
    return new ceres::AutoDiffCostFunction<RefractiveDepthCost, 1, kIntrinsicsBlockSize, 2, 1, 1, 1,
                                           kPoseBlockSize>(
        new RefractiveDepthCost(u_px, v_px, reported_z_m, sigma_m, constants));
  }

 private:
  double u_px_, v_px_, z_m_, inv_sigma_;
  RefractiveInverseConstants c_;
};

// A Gaussian prior on N scalars of one block: residual_i = (x_i - mean_i) / sigma_i; a sigma
// <= 0 leaves that component out (residual 0).
template <int N>
struct GaussianPriorCost {
  GaussianPriorCost(const double* mean, const double* sigma) {
    for (int i = 0; i < N; ++i) {
      mean_[i] = mean[i];
      inv_sigma_[i] = sigma[i] > 0 ? 1.0 / sigma[i] : 0.0;
    }
  }
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int i = 0; i < N; ++i) residual[i] = (x[i] - T(mean_[i])) * T(inv_sigma_[i]);
    return true;
  }
  static ceres::CostFunction* Create(const double* mean, const double* sigma) {
    return new ceres::AutoDiffCostFunction<GaussianPriorCost, N, N>(
        new GaussianPriorCost(mean, sigma));
  }

 private:
  double mean_[N];
  double inv_sigma_[N];
};

}  // namespace aquatof
