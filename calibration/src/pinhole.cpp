#include "aquatof/calibration/pinhole.h"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <string>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#pragma GCC diagnostic pop

#include "aquatof/calibration/refractive_cost.h"
#include "aquatof/calibration/reprojection_report.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"

namespace aquatof {
namespace {

// The corner model of the refractive calibrator without the port: a board corner through the
// pose block and the intrinsics block (refractive_cost.h's layouts) to a pixel; residual =
// projected - observed, in pixels (unweighted, as OpenCV's calibrateCamera).
struct PinholeCornerCost {
  PinholeCornerCost(const Eigen::Vector3d& corner_in_board, const Eigen::Vector2d& observed_px)
      : corner_in_board_(corner_in_board), observed_px_(observed_px) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* pose, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p = CameraFromBoardT(pose, corner_in_board_);
    if (!(Value(p.z()) > 0)) return false;
    T u, v;
    PixelFromUndistortedT(LensFromBlock(intrinsics), p.x() / p.z(), p.y() / p.z(), &u, &v);
    residual[0] = u - T(observed_px_.x());
    residual[1] = v - T(observed_px_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& corner_in_board,
                                     const Eigen::Vector2d& observed_px) {
    return new ceres::AutoDiffCostFunction<PinholeCornerCost, 2, kIntrinsicsBlockSize,
                                           kPoseBlockSize>(
        new PinholeCornerCost(corner_in_board, observed_px));
  }

 private:
  Eigen::Vector3d corner_in_board_;
  Eigen::Vector2d observed_px_;
};

// The views a calibration can use: at least 6 corners, as many image as board points, the board
// plane z = 0 (what the closed-form start needs).
std::vector<BoardView> UsableViews(const std::vector<BoardView>& views) {
  std::vector<BoardView> usable;
  for (const BoardView& v : views) {
    if (v.image_points.size() < 6 || v.image_points.size() != v.object_points.size()) continue;
    for (const Eigen::Vector3d& p : v.object_points)
      if (p.z() != 0)
        throw InputError("", 0, "",
                         "board view " + v.name + ": the board points must lie in its z = 0 plane");
    usable.push_back(v);
  }
  if (usable.size() < 3)
    throw InputError("", 0, "",
                     "too few usable board views for a calibration (need >= 3, have " +
                         std::to_string(usable.size()) + ")");
  return usable;
}

// Hartley's normalisation of 2-D points: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d Normalisation(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  double spread = 0;
  for (const auto& p : points) spread += (p - mean).norm();
  spread /= static_cast<double>(points.size());
  const double s = spread > 0 ? std::sqrt(2.0) / spread : 1.0;
  Eigen::Matrix3d t;
  t << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  return t;
}

// The homography pixel ~ H (x, y, 1) of a view, from all its corners by the normalised direct
// linear transform (no sample consensus: a pure function of the corners).
Eigen::Matrix3d BoardHomography(const BoardView& view) {
  std::vector<Eigen::Vector2d> board, image = view.image_points;
  for (const Eigen::Vector3d& p : view.object_points) board.push_back(p.head<2>());
  const Eigen::Matrix3d tb = Normalisation(board), ti = Normalisation(image);
  Eigen::MatrixXd a(2 * board.size(), 9);
  for (std::size_t i = 0; i < board.size(); ++i) {
    const Eigen::Vector3d x = tb * board[i].homogeneous();
    const Eigen::Vector3d y = ti * image[i].homogeneous();
    const auto r = static_cast<Eigen::Index>(2 * i);
    a.row(r) << x.transpose(), 0, 0, 0, -y.x() * x.transpose();
    a.row(r + 1) << 0, 0, 0, x.transpose(), -y.y() * x.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return ti.inverse() * hn * tb;
}

// Zhang's closed form with the principal point at the image centre and no distortion (the
// start OpenCV's calibrateCamera uses): each homography's columns h1, h2 and diagonals
// (h1 +- h2) / 2 are images of orthogonal directions, linear in 1 / fx^2 and 1 / fy^2.
Intrinsics InitialIntrinsics(const std::vector<Eigen::Matrix3d>& homographies, int width,
                             int height) {
  Intrinsics k;
  k.width_px = width;
  k.height_px = height;
  k.cx_px = 0.5 * (width - 1);
  k.cy_px = 0.5 * (height - 1);
  k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
  Eigen::Matrix3d centre = Eigen::Matrix3d::Identity();
  centre(0, 2) = -k.cx_px;
  centre(1, 2) = -k.cy_px;
  Eigen::MatrixXd a(2 * homographies.size(), 2);
  Eigen::VectorXd b(2 * homographies.size());
  for (std::size_t i = 0; i < homographies.size(); ++i) {
    const Eigen::Matrix3d hc = centre * homographies[i];
    const Eigen::Vector3d h1 = hc.col(0).normalized(), h2 = hc.col(1).normalized();
    const Eigen::Vector3d d1 = (0.5 * (h1 + h2)).normalized(), d2 = (0.5 * (h1 - h2)).normalized();
    const auto r = static_cast<Eigen::Index>(2 * i);
    a.row(r) << h1.x() * h2.x(), h1.y() * h2.y();
    b(r) = -h1.z() * h2.z();
    a.row(r + 1) << d1.x() * d2.x(), d1.y() * d2.y();
    b(r + 1) = -d1.z() * d2.z();
  }
  const Eigen::Vector2d f = a.colPivHouseholderQr().solve(b);
  k.fx_px = std::sqrt(std::abs(1.0 / f.x()));
  k.fy_px = std::sqrt(std::abs(1.0 / f.y()));
  return k;
}

// The camera_from_board pose a homography implies for intrinsics without distortion, as a pose
// block (angle-axis, translation), with the board in front of the camera.
std::array<double, kPoseBlockSize> InitialPose(const Eigen::Matrix3d& homography,
                                               const Intrinsics& k) {
  Eigen::Matrix3d kinv = Eigen::Matrix3d::Identity();
  kinv(0, 0) = 1.0 / k.fx_px;
  kinv(1, 1) = 1.0 / k.fy_px;
  kinv(0, 2) = -k.cx_px / k.fx_px;
  kinv(1, 2) = -k.cy_px / k.fy_px;
  Eigen::Matrix3d m = kinv * homography;
  double scale = 1.0 / m.col(0).norm();
  if (m(2, 2) * scale < 0) scale = -scale;  // the board's origin at positive z
  m *= scale;
  Eigen::Matrix3d r;
  r.col(0) = m.col(0);
  r.col(1) = m.col(1);
  r.col(2) = m.col(0).cross(m.col(1));
  // The nearest rotation (the columns are orthonormal only without noise).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) r = -r;
  std::array<double, kPoseBlockSize> pose{};
  ceres::RotationMatrixToAngleAxis(r.data(), pose.data());  // Eigen's column-major storage
  pose[3] = m(0, 2);
  pose[4] = m(1, 2);
  pose[5] = m(2, 2);
  return pose;
}

// The solver state: the intrinsics block and one pose block per view.
struct PinholeState {
  std::array<double, kIntrinsicsBlockSize> intrinsics{};
  std::vector<std::array<double, kPoseBlockSize>> poses;
};

// One residual block per corner; the coefficients the options fix are held by a subset
// manifold.
void BuildProblem(const std::vector<BoardView>& views, const PinholeCalibrationOptions& options,
                  PinholeState* s, ceres::Problem* problem) {
  for (std::size_t v = 0; v < views.size(); ++v)
    for (std::size_t i = 0; i < views[v].image_points.size(); ++i)
      problem->AddResidualBlock(
          PinholeCornerCost::Create(views[v].object_points[i], views[v].image_points[i]), nullptr,
          s->intrinsics.data(), s->poses[v].data());
  std::vector<int> fixed;
  if (options.zero_tangential) {
    fixed.push_back(6);
    fixed.push_back(7);
  }
  if (options.fix_k3) fixed.push_back(8);
  if (!fixed.empty())
    problem->SetManifold(s->intrinsics.data(),
                         new ceres::SubsetManifold(kIntrinsicsBlockSize, fixed));
}

// Levenberg-Marquardt on one thread (the result is a function of the views alone), converged to
// the last digits (20-30 iterations from the closed-form start).
ceres::Solver::Summary Solve(ceres::Problem* problem, PinholeState& s) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (auto& p : s.poses) ordering->AddElementToGroup(p.data(), 0);
  ordering->AddElementToGroup(s.intrinsics.data(), 1);
  so.linear_solver_ordering = ordering;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-16;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  return summary;
}

// The intrinsics' covariance of the least-squares estimate with the poses marginalised, scaled by
// the residual variance sum(r^2) / (2 N - p) of the N corners and p free parameters (Hartley &
// Zisserman, 2004, section 5.1.3), into the standard deviations (fixed coefficients get 0) and,
// when all nine are free, the full matrix; nothing if the Jacobian is rank-deficient.
void IntrinsicsUncertainty(ceres::Problem* problem, const PinholeState& s, double sum_squares,
                           std::size_t corners, const PinholeCalibrationOptions& options,
                           Calibration* out) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> block = {
      {s.intrinsics.data(), s.intrinsics.data()}};
  out->std.clear();
  out->intrinsics_covariance.reset();
  if (!covariance.Compute(block, problem)) return;
  std::array<double, kIntrinsicsBlockSize * kIntrinsicsBlockSize> c{};
  covariance.GetCovarianceBlock(s.intrinsics.data(), s.intrinsics.data(), c.data());
  const int fixed = (options.zero_tangential ? 2 : 0) + (options.fix_k3 ? 1 : 0);
  const double free_parameters =
      kIntrinsicsBlockSize - fixed + kPoseBlockSize * static_cast<double>(s.poses.size());
  const double sigma2 = sum_squares / (2.0 * static_cast<double>(corners) - free_parameters);
  for (int i = 0; i < kIntrinsicsBlockSize; ++i)
    out->std[kIntrinsicNames[i]] = std::sqrt(
        std::max(0.0, c[static_cast<std::size_t>(i * kIntrinsicsBlockSize + i)]) * sigma2);
  if (fixed > 0) return;
  Eigen::Matrix<double, kIntrinsicsBlockSize, kIntrinsicsBlockSize> m;
  for (int i = 0; i < kIntrinsicsBlockSize; ++i)
    for (int j = 0; j < kIntrinsicsBlockSize; ++j)
      m(i, j) = c[static_cast<std::size_t>(i * kIntrinsicsBlockSize + j)] * sigma2;
  out->intrinsics_covariance = m;
}

}  // namespace

Calibration CalibratePinhole(const std::vector<BoardView>& input_views, int width, int height,
                             const PinholeCalibrationOptions& options) {
  options.Check();
  // Set up: the closed-form start from the views' homographies.
  const std::vector<BoardView> views = UsableViews(input_views);
  std::vector<Eigen::Matrix3d> homographies;
  for (const BoardView& v : views) homographies.push_back(BoardHomography(v));
  const Intrinsics start = InitialIntrinsics(homographies, width, height);
  PinholeState s;
  s.intrinsics = {start.fx_px, start.fy_px, start.cx_px, start.cy_px, 0, 0, 0, 0, 0};
  for (const Eigen::Matrix3d& h : homographies) s.poses.push_back(InitialPose(h, start));

  // Add residuals, parameterise, solve.
  ceres::Problem problem;
  BuildProblem(views, options, &s, &problem);
  const ceres::Solver::Summary summary = Solve(&problem, s);
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable())
    throw RuntimeError("the pinhole calibration failed: " + summary.message);

  // Report: the intrinsics, their standard deviations, the RMS over the corners and per view.
  // Every corner is a residual of the fit, so at a usable solution every one projects; one that
  // does not is counted, never averaged in.
  Calibration c;
  c.model = "pinhole";
  const auto& q = s.intrinsics;
  c.intrinsics.width_px = width;
  c.intrinsics.height_px = height;
  c.intrinsics.fx_px = q[0];
  c.intrinsics.fy_px = q[1];
  c.intrinsics.cx_px = q[2];
  c.intrinsics.cy_px = q[3];
  c.intrinsics.k1 = q[4];
  c.intrinsics.k2 = q[5];
  c.intrinsics.p1 = q[6];
  c.intrinsics.p2 = q[7];
  c.intrinsics.k3 = q[8];
  ReprojectionReport report;
  for (std::size_t v = 0; v < views.size(); ++v) {
    report.BeginImage(views[v].name, static_cast<int>(views[v].image_points.size()));
    for (std::size_t i = 0; i < views[v].image_points.size(); ++i) {
      double r[2] = {0, 0};
      if (PinholeCornerCost(views[v].object_points[i], views[v].image_points[i])(
              s.intrinsics.data(), s.poses[v].data(), r))
        report.AddResidual(r[0], r[1]);
      else
        report.AddUnprojected();
    }
  }
  report.WriteTo(&c);
  IntrinsicsUncertainty(&problem, s, report.sum_squares_px2(), report.used_corners(), options, &c);
  return c;
}

std::vector<BoardView> SyntheticBoardViews(const RefractiveCamera& camera,
                                           const std::vector<Eigen::Vector3d>& corners,
                                           const std::vector<Rigid3>& camera_from_board) {
  std::vector<BoardView> views;
  for (std::size_t v = 0; v < camera_from_board.size(); ++v) {
    BoardView view;
    view.name = "synthetic_" + std::to_string(v);
    for (const Eigen::Vector3d& c : corners) {
      const RefractiveCamera::Projection p = camera.Project(camera_from_board[v] * c);
      if (p.status != RayStatus::kOk) continue;
      if (p.pixel.x() < 0 || p.pixel.y() < 0 || p.pixel.x() > camera.width() - 1 ||
          p.pixel.y() > camera.height() - 1)
        continue;
      view.object_points.push_back(c);
      view.image_points.push_back(p.pixel);
    }
    views.push_back(view);
  }
  return views;
}

std::vector<Rigid3> CalibrationBoardPoses(double distance_m, double max_tilt_deg, int count) {
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    // Golden-angle spiral over the field of view, tilts alternating in sign.
    const double r = std::sqrt((i + 0.5) / count);
    const double a = i * 2.399963229728653;
    const double tx = max_tilt_deg * std::sin(2.0 * a) * kDegToRad;
    const double ty = max_tilt_deg * std::cos(3.0 * a) * kDegToRad;
    Rigid3 p;
    p.rotation =
        Eigen::Quaterniond(RotationFromXyzFixed(Eigen::Vector3d(tx, ty, 0.1 * std::sin(a))));
    p.translation =
        Eigen::Vector3d(0.35 * distance_m * r * std::cos(a), 0.28 * distance_m * r * std::sin(a),
                        distance_m * (0.9 + 0.2 * ((i % 3) / 2.0)));
    poses.push_back(p);
  }
  return poses;
}

}  // namespace aquatof
