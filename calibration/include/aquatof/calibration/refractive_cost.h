#pragma once
// The residual model of the refractive calibration as Ceres cost functors: a detected board
// corner through the exact forward projection of core/ (core/port_optics.h's
// ProjectThroughPortT with the air-angle sine lifted to Jets, SolveAirSineT), a ToF range sample
// through the exact inverse (camera.h's UndistortT and PathFromReportedZT, port_optics.h's trace
// and PointAtPathT: RefractiveCamera::PointFromReportedZ's optics), and scalar priors. The
// equations are core's templates, instantiated with ceres::Jet. Public so that tests and
// benchmarks can evaluate them.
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
#include "aquatof/core/number.h"
#include "aquatof/core/port_optics.h"

namespace aquatof {

inline constexpr int kPoseBlockSize = 6;

// Board point -> camera frame with the pose block.
template <typename T>
Eigen::Matrix<T, 3, 1> CameraFromBoardT(const T* pose, const Eigen::Vector3d& p_board) {
  const T pb[3] = {T(p_board.x()), T(p_board.y()), T(p_board.z())};
  T pc[3];
  ceres::AngleAxisRotatePoint(pose, pb, pc);
  return {pc[0] + pose[3], pc[1] + pose[4], pc[2] + pose[5]};
}

// The camera in its housing from the parameter blocks (n_port and the group indices are
// constants; only the phase indices refract).
template <typename T>
RefractiveOpticsT<T> OpticsFromBlocks(const T* intrinsics, const T* tilt, const T& air_gap_m,
                                      const T& thickness_m, const T& n_port, const T& n_water,
                                      const T& n_port_group, const T& n_water_group) {
  RefractiveOpticsT<T> o;
  o.camera.lens = LensFromBlock(intrinsics);
  o.frame = PortFrameFromTilt(tilt[0], tilt[1]);
  o.layers = PortLayersFrom(air_gap_m, thickness_m, n_port, n_water, n_port_group, n_water_group);
  return o;
}

// The exact refractive forward projection of a camera-frame point to a pixel (no window or
// image bounds: a detected corner passed both). False if the point is not beyond the port (or
// its air ray does not point forward).
template <typename T>
bool ProjectRefractiveT(const T* intrinsics, const T* tilt, const T& air_gap_m,
                        const T& thickness_m, const T& n_port, const T& n_water,
                        const Eigen::Matrix<T, 3, 1>& p_camera, T* u, T* v) {
  if (!(Value(air_gap_m) >= 0.0)) return false;
  // (The group indices do not enter a pixel.)
  const RefractiveOpticsT<T> o =
      OpticsFromBlocks(intrinsics, tilt, air_gap_m, thickness_m, n_port, n_water, T(1), T(1));
  PortProjectionT<T> p;
  ProjectThroughPortT(
      o, p_camera.x(), p_camera.y(), p_camera.z(),
      [&](const AxialPointT<T>& q) { return SolveAirSineT(o.layers, q.outside_m, q.rho_m); }, &p);
  if (!(Value(p.point.outside_m) > 0.0) || !(Value(p.ray.dz) > 1e-9)) return false;
  *u = p.u;
  *v = p.v;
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
  const RefractiveOpticsT<T> o =
      OpticsFromBlocks(k, tilt, air_gap_m, thickness_m, T(c.n_port_phase), n_water,
                       T(c.n_port_group), n_water * T(c.water_group_per_phase));
  T xd, yd, xu, yu;
  DistortedFromPixelT(o.camera.lens, T(u_px), T(v_px), &xd, &yd);
  if (!UndistortT(o.camera.lens, xd, yd, &xu, &yu)) return false;
  const T path = PathFromReportedZT(T(reported_z_m), xu, yu);
  const Eigen::Matrix<T, 3, 1> d = RayFromUndistortedT(xu, yu);
  const Eigen::Matrix<T, 3, 1> normal(o.frame.r[0][2], o.frame.r[1][2], o.frame.r[2][2]);
  LayerTraceT<T> trace;
  if (!TraceToInnerFaceT(Eigen::Matrix<T, 3, 1>::Zero().eval(), d, normal, o.layers, &trace) ||
      !TraceThroughPortT(d, normal, o.layers, &trace))
    return false;
  *point = PointAtPathT(o.layers, trace, path);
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

// An in-air board corner (the joint calibration's in-air views: the camera without its housing):
// the board point through the pose and the lens alone, residual = (projected - observed) /
// sigma_px, 2 values; blocks intrinsics[9], pose[6].
struct AirCornerCost {
  AirCornerCost(const Eigen::Vector3d& corner_in_board, const Eigen::Vector2d& observed_px,
                double sigma_px)
      : corner_in_board_(corner_in_board), observed_px_(observed_px), inv_sigma_(1.0 / sigma_px) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* pose, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p = CameraFromBoardT(pose, corner_in_board_);
    if (!(Value(p.z()) > 0)) return false;
    T u, v;
    PixelFromUndistortedT(LensFromBlock(intrinsics), p.x() / p.z(), p.y() / p.z(), &u, &v);
    residual[0] = (u - T(observed_px_.x())) * T(inv_sigma_);
    residual[1] = (v - T(observed_px_.y())) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& corner_in_board,
                                     const Eigen::Vector2d& observed_px, double sigma_px) {
    return new ceres::AutoDiffCostFunction<AirCornerCost, 2, kIntrinsicsBlockSize, kPoseBlockSize>(
        new AirCornerCost(corner_in_board, observed_px, sigma_px));
  }

 private:
  Eigen::Vector3d corner_in_board_;
  Eigen::Vector2d observed_px_;
  double inv_sigma_;
};

// A Gaussian prior on a whole block with a full covariance C: residual = L^T (x - mean) with
// L L^T = C^-1 (the Cholesky factor of the information), so that |residual|^2 is the
// Mahalanobis distance. C must be positive definite (the caller checks).
template <int N>
struct GaussianPriorFullCost {
  GaussianPriorFullCost(const double* mean, const Eigen::Matrix<double, N, N>& sqrt_information_t)
      : w_(sqrt_information_t) {
    for (int i = 0; i < N; ++i) mean_[i] = mean[i];
  }
  template <typename T>
  bool operator()(const T* x, T* residual) const {
    for (int i = 0; i < N; ++i) {
      residual[i] = T(0);
      for (int j = 0; j < N; ++j) residual[i] += T(w_(i, j)) * (x[j] - T(mean_[j]));
    }
    return true;
  }
  static ceres::CostFunction* Create(const double* mean,
                                     const Eigen::Matrix<double, N, N>& sqrt_information_t) {
    return new ceres::AutoDiffCostFunction<GaussianPriorFullCost, N, N>(
        new GaussianPriorFullCost(mean, sqrt_information_t));
  }

 private:
  double mean_[N];
  Eigen::Matrix<double, N, N> w_;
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
