#include "aquatof/core/refractive_camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "aquatof/core/error.h"

#include <tbb/parallel_for.h>
#include <atomic>

namespace aquatof {

RefractiveCamera::RefractiveCamera(const Intrinsics& intrinsics, const FlatPort& port)
    : intrinsics_(intrinsics), port_(port) {
  intrinsics_.Check();
  const int w = intrinsics_.width_px, h = intrinsics_.height_px;
  lattice_w_ = 2 * w + 1;
  lattice_h_ = 2 * h + 1;
  lattice_.resize(static_cast<std::size_t>(lattice_w_) * lattice_h_);
  std::atomic<int> failed_index{-1};
  tbb::parallel_for(0, lattice_h_, [&](int j) {
    for (int i = 0; i < lattice_w_; ++i) {
      const double u = 0.5 * i - 0.5, v = 0.5 * j - 0.5;
      const UndistortResult r = Undistort(intrinsics_, DistortedFromPixel(intrinsics_, u, v));
      if (!r.converged) failed_index = j * lattice_w_ + i;
      lattice_[static_cast<std::size_t>(j) * lattice_w_ + i] = r.xu;
    }
  });
  if (failed_index >= 0) {
    std::ostringstream msg;
    msg << "the lens distortion model cannot be inverted at pixel ("
        << 0.5 * (failed_index % lattice_w_) - 0.5 << ", "
        << 0.5 * (failed_index / lattice_w_) - 0.5 << "); check k1, k2, p1, p2, k3";
    throw InputError("", 0, "sensor.intrinsics", msg.str());
  }
  pixels_.resize(static_cast<std::size_t>(w) * h);
  tbb::parallel_for(0, h, [&](int v) {
    for (int u = 0; u < w; ++u) {
      PixelRay& p = pixels_[static_cast<std::size_t>(v) * w + u];
      p.xu = lattice_[static_cast<std::size_t>(2 * v + 1) * lattice_w_ + (2 * u + 1)];
      p.z_per_path = 1.0 / std::sqrt(p.xu.squaredNorm() + 1.0);
      p.dir_air = RayFromUndistorted(p.xu);
      p.trace = port_.TraceFromCamera(p.dir_air);
    }
  });
}

Eigen::Vector2d RefractiveCamera::UndistortedAt(double u, double v) const {
  const double x = std::clamp(2.0 * (u + 0.5), 0.0, static_cast<double>(lattice_w_ - 1));
  const double y = std::clamp(2.0 * (v + 0.5), 0.0, static_cast<double>(lattice_h_ - 1));
  const int i = std::min(static_cast<int>(x), lattice_w_ - 2);
  const int j = std::min(static_cast<int>(y), lattice_h_ - 2);
  const double fx = x - i, fy = y - j;
  const auto at = [&](int a, int b) -> const Eigen::Vector2d& {
    return lattice_[static_cast<std::size_t>(b) * lattice_w_ + a];
  };
  return (1 - fy) * ((1 - fx) * at(i, j) + fx * at(i + 1, j)) +
         fy * ((1 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1));
}

RefractiveCamera::AffineRay RefractiveCamera::InverseAffine(int u, int v) const {
  AffineRay a;
  const PixelRay& p = Pixel(u, v);
  if (p.trace.status != RayStatus::kOk) return a;
  // p(L) = exit + (L - L_exit) / n_g * d, L = Z / z_per_path.
  const double n_g = port_.outside().n_group;
  a.slope = p.trace.direction_out / (n_g * p.z_per_path);
  a.origin = p.trace.exit_point - (p.trace.group_path_to_exit_m / n_g) * p.trace.direction_out;
  a.min_z_m = p.trace.group_path_to_exit_m * p.z_per_path;
  a.valid = true;
  return a;
}

bool RefractiveCamera::PointFromReportedZ(int u, int v, double z_m, Eigen::Vector3d* point) const {
  const PixelRay& p = Pixel(u, v);
  if (p.trace.status != RayStatus::kOk) return false;
  const double path = PathFromReportedZ(z_m, p.xu);
  if (path < p.trace.group_path_to_exit_m) return false;
  *point = port_.PointAtPath(p.trace, path);
  return true;
}

RefractiveCamera::Projection RefractiveCamera::Project(const Eigen::Vector3d& point) const {
  Projection out;
  const FlatPort::Connection c = port_.Connect(Eigen::Vector3d::Zero(), point, true);
  out.status = c.status;
  if (c.status != RayStatus::kOk) return out;
  if (c.dir_air.z() <= 0) {
    out.status = RayStatus::kMissesPort;
    return out;
  }
  const Eigen::Vector2d xu(c.dir_air.x() / c.dir_air.z(), c.dir_air.y() / c.dir_air.z());
  out.pixel = PixelFromDistorted(intrinsics_, Distort(intrinsics_, xu));
  out.path_m = c.group_path_m;
  out.reported_z_m = ReportedZFromPath(c.group_path_m, xu);
  return out;
}

}  // namespace aquatof
