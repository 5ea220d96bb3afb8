#include "aquatof/core/port.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "aquatof/core/error.h"
#include "aquatof/core/rigid.h"

namespace aquatof {

const char* ToString(RayStatus status) {
  switch (status) {
    case RayStatus::kOk:
      return "ok";
    case RayStatus::kBlockedByFrame:
      return "housing";
    case RayStatus::kTotalInternalReflection:
      return "total_internal_reflection";
    case RayStatus::kMissesPort:
      return "misses_port";
    case RayStatus::kPointNotBeyondPort:
      return "point_not_beyond_port";
  }
  return "unknown";
}

double FresnelTransmittance(double n1, double n2, double cos_i, double cos_t) {
  const double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
  const double rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
  return 1.0 - 0.5 * (rs * rs + rp * rp);
}

FlatPort::FlatPort(const Housing& housing) : options_(housing) {
  options_.Check();
  if (!options_.present) {
    // No layers, whatever the record holds beside `present`.
    options_.air_gap_m = 0;
    options_.thickness_m = 0;
    options_.tilt_rad.setZero();
    options_.window_width_m = options_.window_height_m = 0;
    options_.port = MediumOptics{};
    bare_ = true;
  }
  const Eigen::Matrix3d r =
      RotationFromXyzFixed(Eigen::Vector3d(options_.tilt_rad.x(), options_.tilt_rad.y(), 0.0));
  normal_ = r * Eigen::Vector3d::UnitZ();
  window_x_ = r * Eigen::Vector3d::UnitX();
  window_y_ = r * Eigen::Vector3d::UnitY();
}

FlatPort FlatPort::Bare(const MediumOptics& outside) {
  return FlatPort(BareHousing(outside));
}

bool FlatPort::InsideWindow(const Eigen::Vector3d& p) const {
  if (options_.window_width_m > 0 && std::abs(window_x_.dot(p)) > 0.5 * options_.window_width_m)
    return false;
  if (options_.window_height_m > 0 && std::abs(window_y_.dot(p)) > 0.5 * options_.window_height_m)
    return false;
  return true;
}

FlatPort::Trace FlatPort::TraceFrom(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                    bool apply_window, bool fresnel) const {
  Trace tr;
  const double g = options_.air_gap_m - normal_.dot(origin);
  tr.cos_air = normal_.dot(d);
  if (g < 0 || tr.cos_air <= 1e-12) return tr;  // kMissesPort
  tr.axial_air_m = g;
  const double t1 = g / tr.cos_air;
  const Eigen::Vector3d p_in = origin + t1 * d;
  if (apply_window && !InsideWindow(p_in)) {
    tr.status = RayStatus::kBlockedByFrame;
    return tr;
  }
  const double n_p = options_.port.n_phase;
  const double n_w = options_.outside.n_phase;
  Eigen::Vector3d d_port, d_out;
  if (!Refract(d, normal_, 1.0 / n_p, &d_port, &tr.cos_port) ||
      !Refract(d_port, normal_, n_p / n_w, &d_out, &tr.cos_out)) {
    tr.status = RayStatus::kTotalInternalReflection;
    return tr;
  }
  const double t2 = options_.thickness_m / tr.cos_port;
  tr.exit_point = p_in + t2 * d_port;
  tr.direction_out = d_out.normalized();
  tr.group_path_to_exit_m = t1 + options_.port.n_group * t2;  // air's group index is 1 (relative)
  if (fresnel)
    tr.transmittance = FresnelTransmittance(1.0, n_p, tr.cos_air, tr.cos_port) *
                       FresnelTransmittance(n_p, n_w, tr.cos_port, tr.cos_out);
  tr.status = RayStatus::kOk;
  return tr;
}

FlatPort::Connection FlatPort::Connect(const Eigen::Vector3d& origin, const Eigen::Vector3d& point,
                                       bool apply_window) const {
  Connection c;
  const double g = options_.air_gap_m - normal_.dot(origin);
  const double t = options_.thickness_m;
  const Eigen::Vector3d rel = point - origin;
  const double z = normal_.dot(rel);
  const double w = z - g - t;
  if (g < 0 || w <= 0) return c;  // kPointNotBeyondPort
  const Eigen::Vector3d radial = rel - z * normal_;
  const double rho = radial.norm();
  double s = 0;  // sine of the air angle to the normal
  if (rho > 0) {
    s = SolveAirSine(g, w, rho, -1.0, 100);
    c.dir_air = s * (radial / rho) + std::sqrt(1.0 - s * s) * normal_;
  } else {
    c.dir_air = normal_;
  }
  c.trace = TraceFrom(origin, c.dir_air, apply_window);
  c.status = c.trace.status;
  if (c.status != RayStatus::kOk) return c;
  c.outside_length_m = (point - c.trace.exit_point).norm();
  c.group_path_m = PathAtOutsideLength(c.trace, c.outside_length_m);
  return c;
}

double FlatPort::SolveAirSine(double g, double w, double rho, double initial_sine,
                              int max_iterations) const {
  // The one air-angle solver of core/ (port.h), with this port's thickness and indices.
  return SolveAirSineStack(g, options_.thickness_m, w, rho, options_.port.n_phase,
                           options_.outside.n_phase, initial_sine, max_iterations);
}

double FlatPort::Spreading(const Trace& tr, double s) const {
  double sagittal = 0, meridional = 0;
  SpreadingFactors(tr, s, &sagittal, &meridional);
  return sagittal * meridional;
}

void FlatPort::SpreadingFactors(const Trace& tr, double s, double* sagittal,
                                double* meridional) const {
  const double g = tr.axial_air_m;
  const double t = options_.thickness_m;
  const double n_p = options_.port.n_phase;
  const double n_w = options_.outside.n_phase;
  *sagittal = g / tr.cos_air + t / (n_p * tr.cos_port) + s / n_w;
  *meridional = tr.cos_out * (g / (tr.cos_air * tr.cos_air) +
                              t / (tr.cos_port * tr.cos_port) * tr.cos_air / (n_p * tr.cos_port)) +
                s * tr.cos_air / (n_w * tr.cos_out);
}

}  // namespace aquatof
