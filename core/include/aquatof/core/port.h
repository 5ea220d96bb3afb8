#pragma once
// The flat-port housing: a stack of parallel planar layers (air gap, port, outside medium) in
// front of the camera's centre of projection (physics.md section 2). Every ray of the camera
// passes through the port's axis (the normal through the centre of projection), so the system is
// an axial camera. All indices are RELATIVE TO AIR (see media.h). Camera frame, metres.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "aquatof/core/housing.h"
#include "aquatof/core/media.h"

namespace aquatof {

enum class RayStatus : std::uint8_t {
  kOk = 0,
  kBlockedByFrame = 1,           // outside the port window: the ray hits the housing frame
  kTotalInternalReflection = 2,  // guard; cannot happen for a camera in air behind the layers
  kMissesPort = 3,               // travels away from (or parallel to) the port
  kPointNotBeyondPort = 4,       // Connect(): the target is not in the outside medium
};
const char* ToString(RayStatus status);

// Vector Snell refraction with the PHASE index (physics.md section 2). `normal` is the interface
// normal oriented ALONG the propagation (dot(normal, d) > 0), d a unit vector, eta = n1 / n2.
// d_out = eta d + (cos_t - eta cos_i) normal, cos_t = sqrt(1 - eta^2 (1 - cos_i^2)).
// Returns false on total internal reflection (the root is imaginary); *out is then untouched.
template <typename Vec, typename T>
bool Refract(const Vec& d, const Vec& normal, const T& eta, Vec* out, T* cos_t_out = nullptr) {
  using std::sqrt;
  const T cos_i = normal.dot(d);
  const T k = T(1) - eta * eta * (T(1) - cos_i * cos_i);
  if (k < T(0)) return false;
  const T cos_t = sqrt(k);
  *out = eta * d + (cos_t - eta * cos_i) * normal;
  if (cos_t_out) *cos_t_out = cos_t;
  return true;
}

// Unpolarised Fresnel power transmittance of a dielectric interface, 1 - (Rs + Rp) / 2.
double FresnelTransmittance(double n1, double n2, double cos_i, double cos_t);

class FlatPort {
 public:
  // The housing's layers; !housing.present is a bare sensor (the outside medium starts at the
  // centre of projection). Throws InputError (Housing::Check) for a value out of range.
  explicit FlatPort(const Housing& housing);
  // A bare sensor: no housing, the outside medium starts at the centre of projection.
  static FlatPort Bare(const MediumOptics& outside);

  const Housing& options() const { return options_; }        // the housing it was built from
  const Eigen::Vector3d& normal() const { return normal_; }  // unit, pointing away from camera
  const MediumOptics& outside() const { return options_.outside; }
  bool bare() const { return bare_; }

  // A ray traced from a point in the air behind the port to the outer face.
  struct Trace {
    RayStatus status = RayStatus::kMissesPort;
    Eigen::Vector3d exit_point = Eigen::Vector3d::Zero();     // on the outer face
    Eigen::Vector3d direction_out = Eigen::Vector3d::Zero();  // unit, in the outside medium
    double group_path_to_exit_m = 0;  // one-way group optical path origin -> exit_point
    double cos_air = 1, cos_port = 1, cos_out = 1;  // direction cosines to the port normal
    double transmittance = 1;                       // one-way Fresnel transmittance of both faces
    double axial_air_m = 0;  // air distance from the origin to the inner face, along normal
  };

  // Trace from the centre of projection (origin of the camera frame); applies the window.
  Trace TraceFromCamera(const Eigen::Vector3d& dir_air) const {
    return TraceFrom(Eigen::Vector3d::Zero(), dir_air, true);
  }
  // Trace from any point in the air behind the inner face (e.g. an emitter beside the lens).
  // Without `fresnel`, transmittance is left at 1 (callers that take it per pixel save the cost).
  Trace TraceFrom(const Eigen::Vector3d& origin_air, const Eigen::Vector3d& dir_air,
                  bool apply_window, bool fresnel = true) const;

  // The exact inverse along a traced ray: the point whose one-way group path is path_m.
  Eigen::Vector3d PointAtPath(const Trace& trace, double path_m) const {
    return trace.exit_point +
           ((path_m - trace.group_path_to_exit_m) / options_.outside.n_group) * trace.direction_out;
  }
  // One-way group path of a geometric length in the outside medium.
  double OutsidePath(double outside_length_m) const {
    return options_.outside.n_group * outside_length_m;
  }
  // One-way group path to the point at geometric distance outside_length_m past the exit point.
  double PathAtOutsideLength(const Trace& trace, double outside_length_m) const {
    return trace.group_path_to_exit_m + OutsidePath(outside_length_m);
  }

  // Forward projection: the air ray from origin_air that reaches point (in the outside medium),
  // found by Newton's method on the sine of the air angle in the plane of refraction.
  struct Connection {
    RayStatus status = RayStatus::kPointNotBeyondPort;
    Eigen::Vector3d dir_air = Eigen::Vector3d::UnitZ();
    Trace trace;
    double outside_length_m = 0;  // geometric length from the exit point to the target
    double group_path_m = 0;      // one-way group path origin -> target
  };
  Connection Connect(const Eigen::Vector3d& origin_air, const Eigen::Vector3d& point,
                     bool apply_window) const;
  // The core of Connect: the sine of the air angle to the normal of the ray from a point at
  // axial distance `axial_air_m` behind the inner face that reaches a point `axial_outside_m`
  // beyond the outer face and `radial_m` off the axis through the origin. Newton on
  // g tan(a) + t tan(p) + w tan(o) = rho, from `initial_sine` (< 0: a paraxial guess), at most
  // `max_iterations` steps (converged to 1e-16 long before 100).
  double SolveAirSine(double axial_air_m, double axial_outside_m, double radial_m,
                      double initial_sine, int max_iterations) const;

  // Beam spreading dA_perp / dOmega_air (m^2 per steradian of air-side solid angle) at geometric
  // distance s past the exit point, for a point source at the trace's origin: the generalised
  // r^2 of the inverse-square law (s^2 for a bare sensor in air). Derived in the meridional and
  // sagittal planes of the axial system: J = (h / sin th_a) * (dP/dth_a . perp).
  double Spreading(const Trace& trace, double outside_length_m) const;
  // Its two factors: lateral displacement at the point per radian of air angle in the sagittal
  // (h / sin(th_a)) and the meridional (dP/dth_a . perp) direction; Spreading is their product.
  void SpreadingFactors(const Trace& trace, double outside_length_m, double* sagittal_m,
                        double* meridional_m) const;

 private:
  bool InsideWindow(const Eigen::Vector3d& point_on_inner_face) const;

  Housing options_;
  Eigen::Vector3d normal_;
  Eigen::Vector3d window_x_, window_y_;
  bool bare_ = false;
};

// ---- Templated optics (calibration: Ceres Jets pass through) ----
// The same optics as FlatPort::Connect and FlatPort::TraceFrom from the centre of projection,
// with every quantity an argument of scalar type T, so that a cost functor can differentiate a
// projected pixel or an inverse-model point with respect to the port's normal, air gap,
// thickness and indices. No window check (a detected corner's ray passed it). `value(x)` is the
// double value of a T (the identity for double, the scalar part of a Ceres Jet): the iterative
// solves run in double and are then lifted to T by one Newton step (see SolveAirSineT).
// tests/core/port_template_test.cpp checks every function here against FlatPort.

// Port normal of Housing::tilt_rad = (tx, ty): Ry(ty) Rx(tx) z =
// (sin ty cos tx, -sin tx, cos ty cos tx).
template <typename T>
Eigen::Matrix<T, 3, 1> PortNormalFromTilt(const T& tilt_x_rad, const T& tilt_y_rad) {
  using std::cos;
  using std::sin;
  return {sin(tilt_y_rad) * cos(tilt_x_rad), -sin(tilt_x_rad), cos(tilt_y_rad) * cos(tilt_x_rad)};
}

// One Newton update of the air-angle sine s on F(s) = g tan(a) + t tan(p) + w tan(o) - rho with
// Snell's invariant s = sin(a) = n_port sin(p) = n_out sin(o) (tan = s / sqrt(n^2 - s^2)): the
// equation FlatPort::SolveAirSine solves (g, t, w: axial air, port and outside lengths, m; rho:
// the target's distance from the port axis, m; indices phase, relative to air).
template <typename T>
T AirSineNewtonStep(const T& g, const T& t, const T& w, const T& rho, const T& n_port,
                    const T& n_out, const T& s) {
  using std::sqrt;
  const T ca = T(1) - s * s, cp = n_port * n_port - s * s, co = n_out * n_out - s * s;
  const T sa = sqrt(ca), sp = sqrt(cp), so = sqrt(co);
  const T df = g / (ca * sa) + t * n_port * n_port / (cp * sp) + w * n_out * n_out / (co * so);
  const T f = g * s / sa + t * s / sp + w * s / so - rho;
  return s - f / df;
}

// The air-angle solve with the thickness and indices as arguments (FlatPort::SolveAirSine calls
// it with its own): a safeguarded Newton iteration (F is increasing and convex on [0, s_max), so
// the iterates land right of the root after one step and then decrease to it), from the
// paraxial start.
inline double SolveAirSineStack(double g, double t, double w, double rho, double n_port,
                                double n_out, double initial_sine, int max_iterations) {
  if (!(rho > 0)) return 0.0;
  const double s_max = std::min({1.0, n_port, n_out});
  double s = initial_sine >= 0 && initial_sine < s_max
                 ? initial_sine
                 : std::min(rho / (g + t / n_port + w / n_out), 0.5 * s_max);
  for (int it = 0; it < max_iterations; ++it) {
    double next = AirSineNewtonStep(g, t, w, rho, n_port, n_out, s);
    if (next >= s_max) next = 0.5 * (s + s_max);
    if (next < 0) next = 0.5 * s;
    const double step = std::abs(next - s);
    s = next;
    if (step < 1e-16) break;
  }
  return s;
}

// The templated solve. The root s0 is found in double, then refined by ONE Newton step in T:
// its value is s0 (F(s0) = 0 to rounding) and its derivatives are those of the implicit
// function theorem, ds/dq = -(dF/dq) / (dF/ds), exact at the root (the step's other terms carry
// the factor F(s0) = 0).
template <typename T, typename ValueFn>
T SolveAirSineT(const T& g, const T& t, const T& w, const T& rho, const T& n_port, const T& n_out,
                ValueFn value) {
  const double s0 = SolveAirSineStack(value(g), value(t), value(w), value(rho), value(n_port),
                                      value(n_out), -1.0, 100);
  return AirSineNewtonStep(g, t, w, rho, n_port, n_out, T(s0));
}

// Forward projection from the centre of projection: the unit air direction that reaches
// `point` (camera frame, m, in the outside medium) through parallel layers with unit `normal`
// (pointing away from the camera), air gap g and port thickness t (m), phase indices relative
// to air. Returns false if the point is not beyond the outer face. FlatPort::Connect's dir_air.
template <typename T, typename ValueFn>
bool ConnectFromCameraT(const Eigen::Matrix<T, 3, 1>& point, const Eigen::Matrix<T, 3, 1>& normal,
                        const T& air_gap_m, const T& thickness_m, const T& n_port, const T& n_out,
                        ValueFn value, Eigen::Matrix<T, 3, 1>* dir_air) {
  using std::sqrt;
  const T z = normal.dot(point);
  const T w = z - air_gap_m - thickness_m;
  if (!(value(w) > 0.0) || value(air_gap_m) < 0.0) return false;
  const Eigen::Matrix<T, 3, 1> radial = point - z * normal;
  const T rho2 = radial.squaredNorm();
  if (!(value(rho2) > 1e-30)) {
    // On the axis: the normal itself, plus the paraxial first-order term (s / rho -> 1 / (g +
    // t / n_port + w / n_out) as rho -> 0), so that the derivatives are right there too (rho's
    // own derivative is undefined on the axis, dir_air's is not).
    *dir_air = normal + radial / (air_gap_m + thickness_m / n_port + w / n_out);
    return true;
  }
  const T rho = sqrt(rho2);
  const T s = SolveAirSineT(air_gap_m, thickness_m, w, rho, n_port, n_out, value);
  *dir_air = (s / rho) * radial + sqrt(T(1) - s * s) * normal;
  return true;
}

// A ray from the centre of projection along the unit air direction `dir_air`, traced through
// the layers (FlatPort::TraceFrom from the origin): the exit point on the outer face, the unit
// direction in the outside medium and the one-way group path to the exit point (air's group
// index is 1; the port's is n_port_group). False if the ray misses the port (or, as a guard,
// is totally internally reflected).
template <typename T>
struct LayerTraceT {
  Eigen::Matrix<T, 3, 1> exit_point;
  Eigen::Matrix<T, 3, 1> direction_out;
  T group_path_to_exit_m;
};
template <typename T, typename ValueFn>
bool TraceFromCameraT(const Eigen::Matrix<T, 3, 1>& dir_air, const Eigen::Matrix<T, 3, 1>& normal,
                      const T& air_gap_m, const T& thickness_m, const T& n_port,
                      const T& n_port_group, const T& n_out, ValueFn value, LayerTraceT<T>* trace) {
  const T cos_air = normal.dot(dir_air);
  if (!(value(cos_air) > 1e-12) || value(air_gap_m) < 0.0) return false;
  const T t1 = air_gap_m / cos_air;
  Eigen::Matrix<T, 3, 1> d_port, d_out;
  T cos_port, cos_out;
  if (!Refract(dir_air, normal, T(1) / n_port, &d_port, &cos_port) ||
      !Refract(d_port, normal, n_port / n_out, &d_out, &cos_out))
    return false;
  const T t2 = thickness_m / cos_port;
  trace->exit_point = t1 * dir_air + t2 * d_port;
  trace->direction_out = d_out / d_out.norm();
  trace->group_path_to_exit_m = t1 + n_port_group * t2;
  return true;
}

}  // namespace aquatof
