#include "aquatof/recon/icp.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "aquatof/core/error.h"
#include "projectors.h"

namespace aquatof {
namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename T>
std::string Str(T value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

// x - x is 0 for a finite value and NaN for NaN or an infinity: one test for all three.
bool AllFinite(const Eigen::Vector3f& x) {
  return (x.x() - x.x()) + (x.y() - x.y()) + (x.z() - x.z()) == 0.0f;
}

void CheckMap(const VertexNormalMap& map, const std::string& what) {
  const std::size_t n = static_cast<std::size_t>(map.width) * map.height;
  if (map.width < 0 || map.height < 0 || map.vertices.size() != n || map.normals.size() != n)
    throw InputError("", 0, what,
                     "has " + Str(map.vertices.size()) + " vertices and " +
                         Str(map.normals.size()) + " normals for " + Str(map.width) + " x " +
                         Str(map.height) + " pixels");
}

// Sums of one image row, added in a fixed order (column order within the row, then row order),
// so that the total does not depend on how TBB splits the rows.
struct RowSums {
  std::array<double, 21> ata{};  // upper triangle of J^T J, row-major
  std::array<double, 6> atr{};   // J^T r
  double r2 = 0;                 // sum of squared residuals
  double radius2 = 0;            // sum of |p - centroid|^2
  std::array<double, 3> arm{};   // sum of p - centroid
  long count = 0;

  void Add(const RowSums& o) {
    for (std::size_t i = 0; i < ata.size(); ++i) ata[i] += o.ata[i];
    for (std::size_t i = 0; i < atr.size(); ++i) atr[i] += o.atr[i];
    r2 += o.r2;
    radius2 += o.radius2;
    for (std::size_t i = 0; i < arm.size(); ++i) arm[i] += o.arm[i];
    count += o.count;
  }
};

struct LevelStats {
  long valid = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();  // camera frame, of the valid vertices
};

LevelStats ComputeLevelStats(const VertexNormalMap& frame) {
  std::vector<Eigen::Vector3d> row_sum(static_cast<std::size_t>(frame.height),
                                       Eigen::Vector3d::Zero());
  std::vector<long> row_count(static_cast<std::size_t>(frame.height), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, frame.height),
                    [&](const tbb::blocked_range<int>& rows) {
                      for (int v = rows.begin(); v != rows.end(); ++v) {
                        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
                        long count = 0;
                        for (int u = 0; u < frame.width; ++u) {
                          const std::size_t i = frame.index(u, v);
                          if (!AllFinite(frame.vertices[i]) || !AllFinite(frame.normals[i]))
                            continue;
                          sum += frame.vertices[i].cast<double>();
                          ++count;
                        }
                        row_sum[static_cast<std::size_t>(v)] = sum;
                        row_count[static_cast<std::size_t>(v)] = count;
                      }
                    });
  LevelStats stats;
  for (std::size_t v = 0; v < row_sum.size(); ++v) {
    stats.mean += row_sum[v];
    stats.valid += row_count[v];
  }
  if (stats.valid > 0) stats.mean /= static_cast<double>(stats.valid);
  return stats;
}

// Everything one association pass needs. Per-pixel geometry is float (world coordinates of
// metres: ~0.2 um rounding, far below the noise); the sums are double.
struct Association {
  const ProjectiveModel* model;
  const VertexNormalMap* frame;
  const VertexNormalMap* model_world;
  Eigen::Matrix3f rotation;  // world_from_camera, current estimate
  Eigen::Vector3f translation;
  Eigen::Matrix3f model_rotation;  // model camera from current camera
  Eigen::Vector3f model_translation;
  Eigen::Vector3f centroid;  // world, the linearisation point
  float max_distance2;
  float min_cos_angle;
};

// Sum of x[i] y[i] over i < n in double: four interleaved partial sums (vectorised), added in a
// fixed order, then the tail; the result depends on the data only.
double Dot(const double* x, const double* y, int n) {
  double acc[4] = {0.0, 0.0, 0.0, 0.0};
  int i = 0;
  for (; i + 4 <= n; i += 4)
    for (int l = 0; l < 4; ++l) acc[l] += x[i + l] * y[i + l];
  double sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
  for (; i < n; ++i) sum += x[i] * y[i];
  return sum;
}

// One image row. The frame vertices are moved into the model camera and projected 32 at a time
// (the model's ProjectBatch: its projection in float, vectorised, projectors.h); association is per
// vertex. The inliers' Jacobian rows, residuals and lever arms (float, as computed) are kept as
// columns in double and summed afterwards (Dot: exact products, double sums), which keeps the 6 x 6
// system out of the association loop's registers.
RowSums AccumulateRow(const Association& a, int v) {
  using fusion_detail::kLanes;
  using fusion_detail::Lane;
  RowSums s;
  const VertexNormalMap& frame = *a.frame;
  const VertexNormalMap& world = *a.model_world;
  const int mw = world.width, mh = world.height;
  const Eigen::Matrix3f& r = a.model_rotation;
  const Eigen::Vector3f& t = a.model_translation;
  // Columns: c = arm x n (3), n (3), residual, arm (3); at most one entry per pixel of the row.
  constexpr int kColumns = 10;
  thread_local std::vector<double> buffer;
  const std::size_t stride = static_cast<std::size_t>(frame.width);
  buffer.resize(kColumns * stride);
  double* col[kColumns];
  for (int c = 0; c < kColumns; ++c) col[c] = buffer.data() + static_cast<std::size_t>(c) * stride;
  int count = 0;
  for (int u0 = 0; u0 < frame.width; u0 += kLanes) {
    const int lanes = std::min(kLanes, frame.width - u0);
    Lane px = Lane::Zero(), py = Lane::Zero(), pz = Lane::Zero();
    bool usable[kLanes] = {};
    for (int k = 0; k < lanes; ++k) {
      const std::size_t i = frame.index(u0 + k, v);
      const Eigen::Vector3f& vertex = frame.vertices[i];
      usable[k] = AllFinite(vertex) && AllFinite(frame.normals[i]);
      if (!usable[k]) continue;
      const Eigen::Vector3f q = r * vertex + t;
      px[k] = q.x(), py[k] = q.y(), pz[k] = q.z();
    }
    ProjectionBatch projection;
    a.model->ProjectBatch(px.data(), py.data(), pz.data(), &projection);
    for (int k = 0; k < lanes; ++k) {
      if (!usable[k] || !projection.ok[k]) continue;
      const float pu = projection.u[k], pv = projection.v[k];
      // Nearest pixel; truncation is floor for the non-negative values kept.
      if (!(pu >= -0.5f && pv >= -0.5f)) continue;
      const int mu = static_cast<int>(pu + 0.5f), mv = static_cast<int>(pv + 0.5f);
      if (mu >= mw || mv >= mh) continue;
      const std::size_t j = world.index(mu, mv);
      const Eigen::Vector3f& m = world.vertices[j];
      const Eigen::Vector3f& n = world.normals[j];
      if (!AllFinite(m) || !AllFinite(n)) continue;
      const std::size_t i = frame.index(u0 + k, v);
      const Eigen::Vector3f p = a.rotation * frame.vertices[i] + a.translation;
      const Eigen::Vector3f diff = p - m;
      if (diff.squaredNorm() > a.max_distance2) continue;
      if ((a.rotation * frame.normals[i]).dot(n) < a.min_cos_angle) continue;
      const Eigen::Vector3f arm = p - a.centroid;
      const Eigen::Vector3f c = arm.cross(n);
      const float values[kColumns] = {c.x(), c.y(),       c.z(),   n.x(),   n.y(),
                                      n.z(), n.dot(diff), arm.x(), arm.y(), arm.z()};
      for (int e = 0; e < kColumns; ++e) col[e][count] = static_cast<double>(values[e]);
      ++count;
    }
  }
  // J^T J (upper triangle, row-major), J^T r with J = (c, n), and the residual and arm sums.
  std::size_t k = 0;
  for (int row = 0; row < 6; ++row) {
    for (int c = row; c < 6; ++c) s.ata[k++] = Dot(col[row], col[c], count);
    s.atr[static_cast<std::size_t>(row)] = Dot(col[row], col[6], count);
  }
  s.r2 = Dot(col[6], col[6], count);
  s.radius2 = Dot(col[7], col[7], count) + Dot(col[8], col[8], count) + Dot(col[9], col[9], count);
  for (int e = 0; e < 3; ++e) {
    double sum = 0;
    for (int i = 0; i < count; ++i) sum += col[7 + e][i];
    s.arm[static_cast<std::size_t>(e)] = sum;
  }
  s.count = count;
  return s;
}

RowSums Accumulate(const Association& a) {
  std::vector<RowSums> rows(static_cast<std::size_t>(a.frame->height));
  tbb::parallel_for(tbb::blocked_range<int>(0, a.frame->height),
                    [&](const tbb::blocked_range<int>& range) {
                      for (int v = range.begin(); v != range.end(); ++v)
                        rows[static_cast<std::size_t>(v)] = AccumulateRow(a, v);
                    });
  RowSums total;
  for (const RowSums& row : rows) total.Add(row);
  return total;
}

// One Gauss-Newton increment: points move as p' = exp(omega) (p - pivot) + pivot + dt.
struct Increment {
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // radians
  Eigen::Vector3d dt = Eigen::Vector3d::Zero();     // metres
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // world
  double lever_m = 0;                               // RMS distance of the inliers from the centroid
  double condition_number = 0;  // of the dimensionless system about the centroid
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& x) {
  Eigen::Matrix3d m;
  m << 0, -x.z(), x.y(), x.z(), 0, -x.x(), -x.y(), x.x(), 0;
  return m;
}

// The normal equations were accumulated with the rotation linearised about `centroid`, where
// rotation and translation decouple best; scaling the rotation by the RMS lever arm L makes the
// system dimensionless (both blocks in metres), so its condition number measures geometry, not
// units, and decides degeneracy. A well-conditioned system is solved as it is (the rigid motion
// does not depend on the pivot). An ill-conditioned one also occurs on the way - the rejection
// can drop a whole wall until the others have pulled the pose closer - so it is solved in the
// eigenbasis, leaving the directions with eigenvalues below lambda_max / max_condition_number
// alone, after moving the pivot to the camera centre: an unconstrained translation then keeps
// the camera where it is (a hand-held camera mostly turns about itself), instead of following
// an arbitrary rotation about the centroid.
Increment SolveStep(const RowSums& sums, const Eigen::Vector3d& centroid,
                    const Eigen::Vector3d& camera_centre, double max_condition_number) {
  Increment step;
  const double n = static_cast<double>(sums.count);
  step.lever_m = std::sqrt(sums.radius2 / n);
  if (!(step.lever_m > 0)) return step;
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  Matrix6d ata;
  Vector6d atr;
  std::size_t k = 0;
  for (int row = 0; row < 6; ++row) {
    for (int col = row; col < 6; ++col) ata(row, col) = ata(col, row) = sums.ata[k++];
    atr(row) = sums.atr[static_cast<std::size_t>(row)];
  }
  auto scaling = [](double lever_m) {
    Vector6d s;
    s << 1 / lever_m, 1 / lever_m, 1 / lever_m, 1, 1, 1;
    return s;
  };
  const Vector6d scale = scaling(step.lever_m);
  const Matrix6d scaled = scale.asDiagonal() * ata * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(scaled, Eigen::EigenvaluesOnly);
  const double lambda_min = eigen.eigenvalues()(0), lambda_max = eigen.eigenvalues()(5);
  step.condition_number =
      lambda_min > 0 ? lambda_max / lambda_min : std::numeric_limits<double>::infinity();
  if (step.condition_number <= max_condition_number) {
    const Vector6d x = scale.asDiagonal() * scaled.ldlt().solve(-(scale.asDiagonal() * atr));
    step.omega = x.head<3>();
    step.dt = x.tail<3>();
    step.pivot = centroid;
    return step;
  }
  // Pivot at the camera centre o: dt_centroid = dt_o + omega x (c - o), i.e. x_c = K x_o.
  const Eigen::Vector3d offset = centroid - camera_centre;
  Matrix6d to_centroid = Matrix6d::Identity();
  to_centroid.bottomLeftCorner<3, 3>() = -Skew(offset);
  const Matrix6d ata_o = to_centroid.transpose() * ata * to_centroid;
  const Vector6d atr_o = to_centroid.transpose() * atr;
  // sum |p - o|^2 = sum |p - c|^2 + 2 (c - o) . sum (p - c) + n |c - o|^2
  const Eigen::Vector3d arm_sum(sums.arm[0], sums.arm[1], sums.arm[2]);
  const double lever_o_m = std::sqrt(
      std::max(0.0, sums.radius2 + 2 * offset.dot(arm_sum) + n * offset.squaredNorm()) / n);
  const Vector6d scale_o = scaling(lever_o_m > 0 ? lever_o_m : step.lever_m);
  const Matrix6d scaled_o = scale_o.asDiagonal() * ata_o * scale_o.asDiagonal();
  const Vector6d rhs_o = -(scale_o.asDiagonal() * atr_o);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen_o(scaled_o);
  const Vector6d& lambda = eigen_o.eigenvalues();
  Vector6d x = Vector6d::Zero();
  for (int e = 5; e >= 0; --e)
    if (lambda(e) > 0 && lambda(e) * max_condition_number >= lambda(5))
      x += (eigen_o.eigenvectors().col(e).dot(rhs_o) / lambda(e)) * eigen_o.eigenvectors().col(e);
  x = scale_o.asDiagonal() * x;
  step.omega = x.head<3>();
  step.dt = x.tail<3>();
  step.pivot = camera_centre;
  return step;
}

}  // namespace

void IcpOptions::Check() const {
  auto fail = [](const char* key, const std::string& value, const char* range) {
    throw InputError("", 0, key, "is " + value + ", must be " + range);
  };
  if (levels < 1 || levels > 3) fail("icp.levels", Str(levels), "in [1, 3]");
  int total = 0;
  for (int l = 0; l < levels; ++l) {
    const int n = iterations[static_cast<std::size_t>(l)];
    if (n < 0 || n > 100)
      fail("icp.iterations", Str(n) + " at level " + Str(l), "in [0, 100] per level");
    total += n;
  }
  if (total == 0) fail("icp.iterations", "0 at every level", "> 0 at one level at least");
  if (!(max_distance_m > 0) || !std::isfinite(max_distance_m))
    fail("icp.max_distance_m", Str(max_distance_m), "> 0 metres");
  if (!(max_angle_deg > 0 && max_angle_deg <= 90))
    fail("icp.max_angle_deg", Str(max_angle_deg), "in (0, 90] degrees");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1))
    fail("icp.min_inlier_fraction", Str(min_inlier_fraction), "in [0, 1]");
  if (!(max_residual_m > 0) || !std::isfinite(max_residual_m))
    fail("icp.max_residual_m", Str(max_residual_m), "> 0 metres");
  if (!(max_motion_m > 0) || !std::isfinite(max_motion_m))
    fail("icp.max_motion_m", Str(max_motion_m), "> 0 metres");
  if (!(max_rotation_deg > 0 && max_rotation_deg <= 180))
    fail("icp.max_rotation_deg", Str(max_rotation_deg), "in (0, 180] degrees");
  if (!(max_condition_number > 1) || !std::isfinite(max_condition_number))
    fail("icp.max_condition_number", Str(max_condition_number), "> 1 and finite");
  if (!(convergence_m >= 0) || !std::isfinite(convergence_m))
    fail("icp.convergence_m", Str(convergence_m), ">= 0 metres");
}

IcpResult TrackFrameToModel(const ProjectiveModel& model,
                            const std::vector<VertexNormalMap>& frame_pyramid,
                            const VertexNormalMap& model_world, const Rigid3& model_pose,
                            const Rigid3& initial, const IcpOptions& options) {
  options.Check();
  if (frame_pyramid.size() < static_cast<std::size_t>(options.levels))
    throw InputError(
        "", 0, "icp frame pyramid",
        "has " + Str(frame_pyramid.size()) + " levels, icp.levels is " + Str(options.levels));
  for (int l = 0; l < options.levels; ++l)
    CheckMap(frame_pyramid[static_cast<std::size_t>(l)], "icp frame pyramid level " + Str(l));
  CheckMap(model_world, "icp model map");
  if (model_world.width != model.width() || model_world.height != model.height())
    throw InputError("", 0, "icp model map",
                     "is " + Str(model_world.width) + " x " + Str(model_world.height) +
                         " pixels, the camera model " + Str(model.width()) + " x " +
                         Str(model.height()));

  IcpResult result;
  result.world_from_camera = initial;
  auto lose = [&](const std::string& why) {
    result.lost = true;
    result.converged = false;
    result.reason = why;
    result.world_from_camera = initial;
    return result;
  };

  Rigid3 pose = initial;
  const Rigid3 model_from_world = model_pose.Inverse();
  const double min_cos_angle = std::cos(options.max_angle_deg * kPi / 180.0);
  long last_valid = 0;
  for (int l = options.levels - 1; l >= 0; --l) {
    const int iterations = options.iterations[static_cast<std::size_t>(l)];
    if (iterations == 0) continue;
    const VertexNormalMap& frame = frame_pyramid[static_cast<std::size_t>(l)];
    const LevelStats stats = ComputeLevelStats(frame);
    if (stats.valid == 0) return lose("no valid vertices in the frame at pyramid level " + Str(l));
    last_valid = stats.valid;
    for (int it = 0; it < iterations; ++it) {
      Association a;
      a.model = &model;
      a.frame = &frame;
      a.model_world = &model_world;
      a.rotation = pose.rotation.toRotationMatrix().cast<float>();
      a.translation = pose.translation.cast<float>();
      const Rigid3 model_from_camera = model_from_world * pose;
      a.model_rotation = model_from_camera.rotation.toRotationMatrix().cast<float>();
      a.model_translation = model_from_camera.translation.cast<float>();
      const Eigen::Vector3d centroid = pose * stats.mean;
      a.centroid = centroid.cast<float>();
      a.max_distance2 = static_cast<float>(options.max_distance_m * options.max_distance_m);
      a.min_cos_angle = static_cast<float>(min_cos_angle);
      const RowSums sums = Accumulate(a);
      ++result.iterations;

      result.inliers = static_cast<int>(sums.count);
      result.inlier_fraction = static_cast<double>(sums.count) / static_cast<double>(stats.valid);
      result.rms_residual_m =
          sums.count > 0 ? std::sqrt(sums.r2 / static_cast<double>(sums.count)) : 0.0;
      if (sums.count < 6 || result.inlier_fraction < options.min_inlier_fraction)
        return lose("too few inliers: " + Str(sums.count) + " of " + Str(stats.valid) +
                    " valid vertices (fraction " + Str(result.inlier_fraction) + " < " +
                    Str(options.min_inlier_fraction) + ") at pyramid level " + Str(l));

      const Increment step = SolveStep(sums, a.centroid.cast<double>(), pose.translation,
                                       options.max_condition_number);
      result.condition_number = step.condition_number;
      if (!(step.lever_m > 0))
        return lose("degenerate geometry: all inliers at one point at pyramid level " + Str(l));

      // Apply p' = dR (p - pivot) + pivot + dt, dR = exp(omega), to the current pose.
      const double angle = step.omega.norm();
      const Eigen::Quaterniond dr =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, step.omega / angle))
                    : Eigen::Quaterniond::Identity();
      pose.rotation = (dr * pose.rotation).normalized();
      pose.translation = dr * (pose.translation - step.pivot) + step.pivot + step.dt;
      const double step_m = step.dt.norm() + angle * step.lever_m;
      result.converged = step_m < options.convergence_m;
      if (result.converged) break;
    }
  }
  if (last_valid == 0) return lose("no pyramid level with iterations");
  if (!(result.condition_number <= options.max_condition_number))
    return lose("degenerate geometry: condition number " + Str(result.condition_number) + " > " +
                Str(options.max_condition_number) + " in the final step");

  if (result.rms_residual_m > options.max_residual_m)
    return lose("residual too large: RMS " + Str(result.rms_residual_m) + " m > " +
                Str(options.max_residual_m) + " m");
  const Rigid3 motion = initial.Inverse() * pose;
  const double motion_m = motion.translation.norm();
  const double rotation_deg = Eigen::AngleAxisd(motion.rotation).angle() * 180.0 / kPi;
  if (motion_m > options.max_motion_m)
    return lose("motion too large: " + Str(motion_m) + " m > " + Str(options.max_motion_m) +
                " m from the initial pose");
  if (rotation_deg > options.max_rotation_deg)
    return lose("rotation too large: " + Str(rotation_deg) + " deg > " +
                Str(options.max_rotation_deg) + " deg from the initial pose");
  result.world_from_camera = pose;
  return result;
}

}  // namespace aquatof
