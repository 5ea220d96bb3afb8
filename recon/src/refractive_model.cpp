#include "aquatof/recon/refractive_model.h"

#include <algorithm>
#include <cmath>

#include "aquatof/core/rigid.h"
#include "projectors.h"

namespace aquatof {

RefractiveModel::RefractiveModel(const RefractiveCamera& camera) : camera_(camera) {
  const FlatPort& port = camera.port();
  const int w = camera.width(), h = camera.height();
  rays_.resize(static_cast<std::size_t>(w) * h);
  double max_sine = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const RefractiveCamera::PixelRay& p = camera.Pixel(u, v);
      MeasurementRay& r = rays_[static_cast<std::size_t>(v) * w + u];
      r.valid = p.trace.status == RayStatus::kOk;
      r.origin = p.trace.exit_point.cast<float>();
      r.direction = p.trace.direction_out.cast<float>();
      const double c = std::clamp(port.normal().dot(p.dir_air), -1.0, 1.0);
      max_sine = std::max(max_sine, std::sqrt(1.0 - c * c));
    }
  const Eigen::Matrix3d r = RotationFromXyzFixed(
      Eigen::Vector3d(port.options().tilt_rad.x(), port.options().tilt_rad.y(), 0.0));
  camera_from_port_ = r;  // columns: R x, R y, R z = normal
  gap_ = port.options().air_gap_m;
  thickness_ = port.options().thickness_m;
  n_port_ = port.options().port.n_phase;
  n_out_ = port.outside().n_phase;
  s_max_ = std::min({1.0 - 1e-9, n_port_ - 1e-9, n_out_ - 1e-9, max_sine + 0.02});

  // rho(s, w) = g tan(a) + t tan(p) + w tan(o), tan = s / sqrt(n^2 - s^2).
  auto rho_of = [&](double s, double water) {
    return gap_ * s / std::sqrt(1 - s * s) + thickness_ * s / std::sqrt(n_port_ * n_port_ - s * s) +
           water * s / std::sqrt(n_out_ * n_out_ - s * s);
  };
  nx_ = 65;
  nq_ = 257;
  q_max_.resize(static_cast<std::size_t>(nx_));
  sine_.resize(static_cast<std::size_t>(nx_) * nq_);
  const double gt = gap_ + thickness_;
  for (int i = 0; i < nx_; ++i) {
    // x = gt / (w + gt); x = 0 is a point at infinity (the water angle alone).
    const double x = static_cast<double>(i) / (nx_ - 1);
    const double water = x > 0 ? gt * (1 - x) / x : 1e9;
    const double q_max = gt > 0 || x == 0
                             ? rho_of(s_max_, std::max(water, 1e-9)) / std::max(water, 1e-9)
                             : rho_of(s_max_, 1.0);
    q_max_[static_cast<std::size_t>(i)] = q_max;
    for (int j = 0; j < nq_; ++j) {
      const double rho = q_max * j / (nq_ - 1) * std::max(water, 1e-9);
      sine_[static_cast<std::size_t>(i) * nq_ + j] =
          port.SolveAirSine(gap_, std::max(water, 1e-9), rho, -1.0, 100);
    }
  }
  q_max_f_.assign(q_max_.begin(), q_max_.end());
  sine_f_.assign(sine_.begin(), sine_.end());
}

double RefractiveModel::TableSine(double x, double q_norm) const {
  const double fx = std::clamp(x, 0.0, 1.0) * (nx_ - 1),
               fq = std::clamp(q_norm, 0.0, 1.0) * (nq_ - 1);
  const int i = std::min(static_cast<int>(fx), nx_ - 2),
            j = std::min(static_cast<int>(fq), nq_ - 2);
  const double a = fx - i, b = fq - j;
  const double* row0 = &sine_[static_cast<std::size_t>(i) * nq_];
  const double* row1 = row0 + nq_;
  return (1 - a) * ((1 - b) * row0[j] + b * row0[j + 1]) +
         a * ((1 - b) * row1[j] + b * row1[j + 1]);
}

bool RefractiveModel::Project(const Eigen::Vector3f& p_cam, float* u, float* v,
                              float* distance) const {
  const Eigen::Vector3d q = camera_from_port_.transpose() * p_cam.cast<double>();  // port frame
  const double gt = gap_ + thickness_;
  const double water = q.z() - gt;
  if (!(water > 1e-6)) return false;
  const double rho = std::hypot(q.x(), q.y());
  double s = 0;
  if (rho > 0) {
    const double x = gt / (water + gt);
    // q_max at this x by linear interpolation of the knots.
    const double fx = x * (nx_ - 1);
    const int i = std::min(static_cast<int>(fx), nx_ - 2);
    const double a = fx - i;
    const double q_max =
        (1 - a) * q_max_[static_cast<std::size_t>(i)] + a * q_max_[static_cast<std::size_t>(i) + 1];
    const double q_norm = rho / water / q_max;
    if (q_norm > 1.0) return false;  // beyond the field of view
    s = camera_.port().SolveAirSine(gap_, water, rho, TableSine(x, q_norm), 1);
  }
  const double c = std::sqrt(1.0 - s * s);
  // The housing frame: the ray must cross the inner face inside the window.
  const Housing& po = camera_.port().options();
  if ((po.window_width_m > 0 || po.window_height_m > 0) && rho > 0) {
    const double r_inner = gap_ * s / c / rho;
    if ((po.window_width_m > 0 && std::abs(q.x() * r_inner) > 0.5 * po.window_width_m) ||
        (po.window_height_m > 0 && std::abs(q.y() * r_inner) > 0.5 * po.window_height_m))
      return false;
  }
  const Eigen::Vector3d dir_port =
      rho > 0 ? Eigen::Vector3d(s * q.x() / rho, s * q.y() / rho, c) : Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d d = camera_from_port_ * dir_port;
  if (!(d.z() > 1e-9)) return false;
  const Intrinsics& k = camera_.intrinsics();
  double xd = 0, yd = 0;
  DistortNormalized(k, d.x() / d.z(), d.y() / d.z(), &xd, &yd);
  const double pu = k.fx_px * xd + k.cx_px, pv = k.fy_px * yd + k.cy_px;
  if (!(pu >= -0.5 && pu < k.width_px - 0.5 && pv >= -0.5 && pv < k.height_px - 0.5)) return false;
  // Distance along the water ray from its exit point.
  const double exit_rho = gap_ * s / c + thickness_ * s / std::sqrt(n_port_ * n_port_ - s * s);
  *u = static_cast<float>(pu);
  *v = static_cast<float>(pv);
  *distance = static_cast<float>(std::hypot(rho - exit_rho, water));
  return true;
}

namespace fusion_detail {

RefractiveParams::RefractiveParams(const RefractiveModel& m)
    : camera(m.camera_.intrinsics()),
      gap(static_cast<float>(m.gap_)),
      thickness(static_cast<float>(m.thickness_)),
      gt(static_cast<float>(m.gap_ + m.thickness_)),
      n_port2(static_cast<float>(m.n_port_ * m.n_port_)),
      n_out2(static_cast<float>(m.n_out_ * m.n_out_)),
      s_max(static_cast<float>(std::min({1.0, m.n_port_, m.n_out_}))),
      nx(m.nx_),
      nq(m.nq_),
      q_max(m.q_max_f_.data()),
      sine(m.sine_f_.data()) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = static_cast<float>(m.camera_from_port_(i, j));
  tilted = !m.camera_from_port_.isIdentity(0.0);
  const Housing& po = m.camera_.port().options();
  half_window_w = po.window_width_m > 0 ? static_cast<float>(0.5 * po.window_width_m) : 0.0f;
  half_window_h = po.window_height_m > 0 ? static_cast<float>(0.5 * po.window_height_m) : 0.0f;
}

}  // namespace fusion_detail
}  // namespace aquatof
