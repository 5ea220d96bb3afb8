#pragma once
// The flat port's optics, once, in every number type (number.h): double for FlatPort and
// RefractiveCamera (sim, tables) and for fusion's RefractiveModel::Project, a Ceres Jet for the
// calibrator's cost functors (calibration/refractive_cost.h), the float lanes of fusion's kernels
// (recon/src/projector_kernels.inc). Masks (And, Select) instead of branches wherever lanes pass;
// every iterative piece is solved in double and lifted to T by ONE Newton step (SolveAirSineT,
// camera.h's UndistortT). Indices are phase indices RELATIVE TO AIR (media.h); camera frame,
// metres. physics.md section 2 derives the equations; tests/core/optics_typed_test.cpp checks that
// every instantiation agrees.
#include <Eigen/Core>

#include "aquatof/core/camera.h"
#include "aquatof/core/number.h"

namespace aquatof {

// a . b summed left to right (as Eigen's vectorised double dot product does; its unvectorised
// reduction, which a Jet takes, associates (a0 b0 + (a1 b1 + a2 b2))), so that every number type
// rounds alike.
template <typename T>
T Dot3(const Eigen::Matrix<T, 3, 1>& a, const Eigen::Matrix<T, 3, 1>& b) {
  return a.x() * b.x() + a.y() * b.y() + a.z() * b.z();
}

// Vector Snell refraction with the PHASE index. `normal` is the interface normal oriented ALONG
// the propagation (dot(normal, d) > 0), d a unit vector, eta = n1 / n2.
// d_out = eta d + (cos_t - eta cos_i) normal, cos_t = sqrt(1 - eta^2 (1 - cos_i^2)).
// Returns false on total internal reflection (the root is imaginary); *out is then untouched.
template <typename T>
bool Refract(const Eigen::Matrix<T, 3, 1>& d, const Eigen::Matrix<T, 3, 1>& normal, const T& eta,
             Eigen::Matrix<T, 3, 1>* out, T* cos_t_out = nullptr) {
  const T cos_i = Dot3(normal, d);
  const T k = T(1) - eta * eta * (T(1) - cos_i * cos_i);
  if (Lt(k, T(0))) return false;
  const T cos_t = Sqrt(k);
  *out = eta * d + (cos_t - eta * cos_i) * normal;
  if (cos_t_out) *cos_t_out = cos_t;
  return true;
}

// ---- The port frame ----
// x and y along the window's edges, z the port normal (away from the camera): camera_from_port,
// r[row][column]. Not `tilted`: the identity, and the projection skips both rotations.
template <typename T>
struct PortFrameT {
  bool tilted = false;
  T r[3][3];
};
// The frame of tilt (tx, ty), rad: Ry(ty) Rx(tx), so the normal is
// (sin ty cos tx, -sin tx, cos ty cos tx) (FlatPort::Options::tilt_rad).
template <typename T>
PortFrameT<T> PortFrameFromTilt(const T& tilt_x_rad, const T& tilt_y_rad) {
  using std::cos;
  using std::sin;
  const T cx = cos(tilt_x_rad), sx = sin(tilt_x_rad), cy = cos(tilt_y_rad), sy = sin(tilt_y_rad);
  return {true, {{cy, sy * sx, sy * cx}, {T(0), cx, -sx}, {-sy, cy * sx, cy * cx}}};
}
template <typename T>
Eigen::Matrix<T, 3, 1> PortNormalFromTilt(const T& tilt_x_rad, const T& tilt_y_rad) {
  const PortFrameT<T> f = PortFrameFromTilt(tilt_x_rad, tilt_y_rad);
  return {f.r[0][2], f.r[1][2], f.r[2][2]};
}
// port_from_camera (the transpose) applied to (x, y, z), and camera_from_port. (As in camera.h,
// the templates fusion's lanes run take the constants' number type C apart from the values' T.)
template <typename C, typename T>
void PortFromCamera(const PortFrameT<C>& f, const T& x, const T& y, const T& z, T* qx, T* qy,
                    T* qz) {
  if (!f.tilted) {
    *qx = x;
    *qy = y;
    *qz = z;
    return;
  }
  *qx = f.r[0][0] * x + f.r[1][0] * y + f.r[2][0] * z;
  *qy = f.r[0][1] * x + f.r[1][1] * y + f.r[2][1] * z;
  *qz = f.r[0][2] * x + f.r[1][2] * y + f.r[2][2] * z;
}
template <typename C, typename T>
void CameraFromPort(const PortFrameT<C>& f, const T& qx, const T& qy, const T& qz, T* x, T* y,
                    T* z) {
  if (!f.tilted) {
    *x = qx;
    *y = qy;
    *z = qz;
    return;
  }
  *x = f.r[0][0] * qx + f.r[0][1] * qy + f.r[0][2] * qz;
  *y = f.r[1][0] * qx + f.r[1][1] * qy + f.r[1][2] * qz;
  *z = f.r[2][0] * qx + f.r[2][1] * qy + f.r[2][2] * qz;
}

// ---- The layers along the normal ----
template <typename T>
struct PortLayersT {
  T air_gap_m;                  // the ray's origin (the centre of projection) to the inner face
  T thickness_m;                // of the port
  T outer_face_m;               // air_gap_m + thickness_m, rounded once
  T n_port, n_out;              // phase indices
  T n_port_sq, n_out_sq;        // their squares
  T s_max;                      // min(1, n_port, n_out): no air-angle sine at or beyond it passes
  T n_port_group, n_out_group;  // group indices (the ToF delay; air's is 1)
};
template <typename T>
PortLayersT<T> PortLayersFrom(const T& air_gap_m, const T& thickness_m, const T& n_port,
                              const T& n_out, const T& n_port_group, const T& n_out_group) {
  return {air_gap_m,       thickness_m,   air_gap_m + thickness_m,       n_port,       n_out,
          n_port * n_port, n_out * n_out, Min(Min(T(1), n_port), n_out), n_port_group, n_out_group};
}
// Member by member: double -> float for the kernels, or the double value of Jet layers.
template <typename To, typename From>
PortLayersT<To> PortLayersCast(const PortLayersT<From>& l) {
  const auto c = [](const From& x) { return static_cast<To>(Value(x)); };
  return {c(l.air_gap_m), c(l.thickness_m), c(l.outer_face_m), c(l.n_port),       c(l.n_out),
          c(l.n_port_sq), c(l.n_out_sq),    c(l.s_max),        c(l.n_port_group), c(l.n_out_group)};
}

// The window in the housing frame: a rectangle in the inner-face plane, centred on the axis,
// edges along the port frame's x and y; an unlimited side is not tested.
template <typename T>
struct PortWindowT {
  bool limited_x = false, limited_y = false;
  T half_width_m, half_height_m;
};
// `mask` and: the inner-face crossing at port-frame lateral position (lateral_x, lateral_y) is in
// the window (false for NaN).
template <typename C, typename T, typename Mask>
Mask WithinWindowT(const PortWindowT<C>& w, const T& lateral_x, const T& lateral_y, Mask mask) {
  const auto outside = [](const T& lateral, const C& half) {
    return Or(Gt(lateral, T(half)), Lt(lateral, T(-half)));
  };
  if (w.limited_x) mask = And(mask, Not(outside(lateral_x, w.half_width_m)));
  if (w.limited_y) mask = And(mask, Not(outside(lateral_y, w.half_height_m)));
  return mask;
}

// ---- The forward projection: the air ray that reaches a point beyond the port ----
// A point in the port frame, as the axial symmetry sees it.
template <typename T>
struct AxialPointT {
  T qx, qy, qz;  // port frame, from the ray's origin
  T outside_m;   // qz - outer_face_m: axial distance beyond the outer face (> 0 in the medium)
  T rho_m;       // distance from the port axis
};
// (The pieces of the projection write into the caller's records: no copies of many-register
// lane values.)
template <typename C, typename T>
void PortAxialPoint(const PortFrameT<C>& f, const PortLayersT<C>& l, const T& x, const T& y,
                    const T& z, AxialPointT<T>* q) {
  PortFromCamera(f, x, y, z, &q->qx, &q->qy, &q->qz);
  q->outside_m = q->qz - l.outer_face_m;
  q->rho_m = Sqrt(q->qx * q->qx + q->qy * q->qy);
}

// Snell's invariant s = sin(air) = n_port sin(port) = n_out sin(out) gives each layer's
// tan = s / sqrt(n^2 - s^2); these are the three 1 / sqrt(n^2 - s^2) (air's n is 1).
template <typename T>
struct InverseRootsT {
  T air, port, out;
};
template <typename C, typename T>
InverseRootsT<T> InverseRoots(const PortLayersT<C>& l, const T& s_sq) {
  return {Div(T(1), Sqrt(T(1) - s_sq)), Div(T(1), Sqrt(l.n_port_sq - s_sq)),
          Div(T(1), Sqrt(l.n_out_sq - s_sq))};
}
// The distance from the axis at which the ray of air sine s is `outside_m` beyond the outer face:
// g tan(air) + t tan(port) + w tan(out).
template <typename C, typename T>
T RadialReachT(const PortLayersT<C>& l, const T& outside_m, const T& s, const InverseRootsT<T>& r) {
  return s * (l.air_gap_m * r.air + l.thickness_m * r.port + outside_m * r.out);
}
template <typename C, typename T>
T RadialReachT(const PortLayersT<C>& l, const T& outside_m, const T& s) {
  return RadialReachT(l, outside_m, s, InverseRoots(l, s * s));
}

// One Newton update of s on F(s) = RadialReach(s) - rho (dtan/ds = n^2 / (n^2 - s^2)^(3/2)).
template <typename C, typename T>
T AirSineNewtonStep(const PortLayersT<C>& l, const T& outside_m, const T& rho_m, const T& s) {
  const InverseRootsT<T> r = InverseRoots(l, s * s);
  const T df = l.air_gap_m * r.air * r.air * r.air +
               (l.thickness_m * l.n_port_sq) * r.port * r.port * r.port +
               outside_m * l.n_out_sq * r.out * r.out * r.out;
  const T f = RadialReachT(l, outside_m, s, r) - rho_m;
  return s - Div(f, df);
}
// The same, kept in [0, s_max): F is increasing and convex there, so from any start the
// iterates land right of the root after one step and then decrease to it.
template <typename C, typename T>
T SafeguardedAirSineStep(const PortLayersT<C>& l, const T& outside_m, const T& rho_m, const T& s) {
  T next = AirSineNewtonStep(l, outside_m, rho_m, s);
  next = Select(Ge(next, T(l.s_max)), T(0.5) * (s + l.s_max), next);
  next = Select(Lt(next, T(0)), T(0.5) * s, next);
  return next;
}
// The paraxial ray: s ~ rho / (g + t / n_port + w / n_out) as rho -> 0; this is the denominator.
template <typename T>
T ParaxialDepth(const PortLayersT<T>& l, const T& outside_m) {
  return l.air_gap_m + Div(l.thickness_m, l.n_port) + Div(outside_m, l.n_out);
}

// The air sine in double: safeguarded Newton from `initial_sine` (outside [0, s_max): the
// paraxial guess), at most `max_iterations` steps (converged to 1e-16 long before 100). 0 on
// the axis.
inline double SolveAirSine(const PortLayersT<double>& l, double outside_m, double rho_m,
                           double initial_sine, int max_iterations) {
  if (!(rho_m > 0)) return 0.0;
  double s = initial_sine >= 0 && initial_sine < l.s_max
                 ? initial_sine
                 : Min(rho_m / ParaxialDepth(l, outside_m), 0.5 * l.s_max);
  for (int it = 0; it < max_iterations; ++it) {
    const double next = SafeguardedAirSineStep(l, outside_m, rho_m, s);
    const double step = std::abs(next - s);
    s = next;
    if (step < 1e-16) break;
  }
  return s;
}
// In T: the root s0 in double, then ONE Newton step in T. Its value is s0 (F(s0) = 0 to
// rounding) and its derivatives those of the implicit function theorem,
// ds/dq = -(dF/dq) / (dF/ds), exact at the root (the step's other terms carry F(s0) = 0).
// 0 on the axis.
template <typename T>
T SolveAirSineT(const PortLayersT<T>& l, const T& outside_m, const T& rho_m) {
  const double s0 =
      SolveAirSine(PortLayersCast<double>(l), Value(outside_m), Value(rho_m), -1.0, 100);
  return Select(Gt(rho_m, T(0)), AirSineNewtonStep(l, outside_m, rho_m, T(s0)), T(0));
}

// The air ray of sine s toward an axial point.
template <typename T>
struct AirRayT {
  T sine, sine_sq, cos_air, inv_cos_air;
  // tan(air) / rho: the ray crosses the inner face at air_gap_m * this * (qx, qy).
  T tan_per_rho;
  T dx, dy, dz;  // unit direction, camera frame
  T xn, yn;      // dx / dz, dy / dz: the undistorted normalised coordinate of the ray
};
template <typename C, typename T>
void AirRayToPoint(const PortFrameT<C>& f, const PortLayersT<C>& l, const AxialPointT<T>& q,
                   const T& s, AirRayT<T>* out) {
  AirRayT<T>& a = *out;
  a.sine = s;
  a.sine_sq = s * s;
  a.cos_air = Sqrt(T(1) - a.sine_sq);
  a.inv_cos_air = Div(T(1), a.cos_air);
  const auto off_axis = Gt(q.rho_m, T(0));
  const T inv_rho = Select(off_axis, Div(T(1), q.rho_m), T(0));
  T sine_per_rho = s * inv_rho;
  a.tan_per_rho = s * a.inv_cos_air * inv_rho;
  if constexpr (DualNumber<T>) {
    // On the axis the ray is the normal, and its derivatives are the paraxial ray's (rho's own
    // derivative is undefined there, the direction's is not).
    const T paraxial = Div(T(1), ParaxialDepth(l, q.outside_m));
    sine_per_rho = Select(off_axis, sine_per_rho, paraxial);
    a.tan_per_rho = Select(off_axis, a.tan_per_rho, paraxial);
  }
  const T lateral_x = sine_per_rho * q.qx, lateral_y = sine_per_rho * q.qy;
  if (!f.tilted) {
    a.dx = lateral_x;
    a.dy = lateral_y;
    a.dz = a.cos_air;
    a.xn = a.tan_per_rho * q.qx;
    a.yn = a.tan_per_rho * q.qy;
    return;
  }
  CameraFromPort(f, lateral_x, lateral_y, a.cos_air, &a.dx, &a.dy, &a.dz);
  const T inv_dz = Div(T(1), a.dz);
  a.xn = a.dx * inv_dz;
  a.yn = a.dy * inv_dz;
}
// The distance from the axis of the ray's exit point on the outer face: g tan(air) + t tan(port).
template <typename C, typename T>
T ExitRadiusT(const PortLayersT<C>& l, const AirRayT<T>& a) {
  return l.air_gap_m * a.sine * a.inv_cos_air +
         Div(l.thickness_m * a.sine, Sqrt(l.n_port_sq - a.sine_sq));
}
// The geometric length from the exit point to the point, in the outside medium.
template <typename C, typename T>
T OutsideLengthT(const PortLayersT<C>& l, const AxialPointT<T>& q, const AirRayT<T>& a) {
  T along = q.rho_m - ExitRadiusT(l, a);
  // On the axis it is 0 and enters squared: no derivative (rho's is undefined there).
  if constexpr (DualNumber<T>) along = Select(Gt(q.rho_m, T(0)), along, T(0));
  return Sqrt(along * along + q.outside_m * q.outside_m);
}
// The port-frame position of the ray's inner-face crossing (for WithinWindowT).
template <typename C, typename T>
void InnerFaceLateral(const PortLayersT<C>& l, const AxialPointT<T>& q, const AirRayT<T>& a,
                      T* lateral_x, T* lateral_y) {
  const T per_q = l.air_gap_m * a.tan_per_rho;
  *lateral_x = q.qx * per_q;
  *lateral_y = q.qy * per_q;
}

// The camera in its housing as the templates see it.
template <typename T>
struct RefractiveOpticsT {
  CameraOpticsT<T> camera;
  PortFrameT<T> frame;
  PortLayersT<T> layers;
  PortWindowT<T> window;
};
template <typename To, typename From>
PortFrameT<To> PortFrameCast(const PortFrameT<From>& f) {
  PortFrameT<To> out;
  out.tilted = f.tilted;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.r[i][j] = static_cast<To>(Value(f.r[i][j]));
  return out;
}
template <typename To, typename From>
PortWindowT<To> PortWindowCast(const PortWindowT<From>& w) {
  return {w.limited_x, w.limited_y, static_cast<To>(Value(w.half_width_m)),
          static_cast<To>(Value(w.half_height_m))};
}
// Member by member (through the double value): double -> float -> float lanes for the kernels.
template <typename To, typename From>
RefractiveOpticsT<To> RefractiveOpticsCast(const RefractiveOpticsT<From>& o) {
  return {CameraOpticsCast<To>(o.camera), PortFrameCast<To>(o.frame), PortLayersCast<To>(o.layers),
          PortWindowCast<To>(o.window)};
}
// The forward projection of a camera-frame point to a pixel: the port frame, the air sine
// (`air_sine(axial point)`: a solve, a lifted solve or a tabulated guess plus a Newton step), the
// air ray, the lens; and the length of the ray in the outside medium.
template <typename T>
struct PortProjectionT {
  AxialPointT<T> point;
  AirRayT<T> ray;
  T u, v;              // pixel (integer = pixel centre)
  T outside_length_m;  // exit point to the point
};
template <typename C, typename T, typename AirSine>
void ProjectThroughPortT(const RefractiveOpticsT<C>& o, const T& x, const T& y, const T& z,
                         AirSine&& air_sine, PortProjectionT<T>* p) {
  PortAxialPoint(o.frame, o.layers, x, y, z, &p->point);
  AirRayToPoint(o.frame, o.layers, p->point, air_sine(p->point), &p->ray);
  PixelFromUndistortedT(o.camera.lens, p->ray.xn, p->ray.yn, &p->u, &p->v);
  p->outside_length_m = OutsideLengthT(o.layers, p->point, p->ray);
}

// ---- The trace: a ray from a point in the air behind the port through the layers ----
template <typename T>
struct LayerTraceT {
  Eigen::Matrix<T, 3, 1> inner_point;    // on the inner face
  Eigen::Matrix<T, 3, 1> exit_point;     // on the outer face
  Eigen::Matrix<T, 3, 1> direction_out;  // unit, in the outside medium
  T inner_path_m;                        // origin -> inner_point (air)
  T group_path_to_exit_m;                // one-way group optical path origin -> exit_point
  T cos_air, cos_port, cos_out;          // direction cosines to the normal
};
// The first leg: from `origin` along the unit air direction d to the inner face, which is
// `air_gap_m` (layers') beyond the camera's centre along `normal`. False if the ray travels away
// from (or parallel to) the port or the origin is beyond the inner face.
template <typename T>
bool TraceToInnerFaceT(const Eigen::Matrix<T, 3, 1>& origin, const Eigen::Matrix<T, 3, 1>& d,
                       const Eigen::Matrix<T, 3, 1>& normal, const PortLayersT<T>& l,
                       LayerTraceT<T>* tr) {
  const T g = l.air_gap_m - Dot3(normal, origin);
  tr->cos_air = Dot3(normal, d);
  if (Lt(g, T(0)) || !Gt(tr->cos_air, T(1e-12))) return false;
  tr->inner_path_m = Div(g, tr->cos_air);
  tr->inner_point = origin + tr->inner_path_m * d;
  return true;
}
// The rest: both refractions, the exit point, the outside direction and the group path. False
// on total internal reflection (a guard: it cannot happen for a camera in air behind the layers).
template <typename T>
bool TraceThroughPortT(const Eigen::Matrix<T, 3, 1>& d, const Eigen::Matrix<T, 3, 1>& normal,
                       const PortLayersT<T>& l, LayerTraceT<T>* tr) {
  Eigen::Matrix<T, 3, 1> d_port, d_out;
  if (!Refract(d, normal, Div(T(1), l.n_port), &d_port, &tr->cos_port) ||
      !Refract(d_port, normal, Div(l.n_port, l.n_out), &d_out, &tr->cos_out))
    return false;
  const T port_path = Div(l.thickness_m, tr->cos_port);
  tr->exit_point = tr->inner_point + port_path * d_port;
  const T norm = Sqrt(Dot3(d_out, d_out));
  tr->direction_out = {Div(d_out.x(), norm), Div(d_out.y(), norm), Div(d_out.z(), norm)};
  tr->group_path_to_exit_m = tr->inner_path_m + l.n_port_group * port_path;
  return true;
}
// The exact inverse along a traced ray: the point whose one-way group path is path_m.
template <typename T>
Eigen::Matrix<T, 3, 1> PointAtPathT(const PortLayersT<T>& l, const LayerTraceT<T>& tr,
                                    const T& path_m) {
  return tr.exit_point + Div(path_m - tr.group_path_to_exit_m, l.n_out_group) * tr.direction_out;
}

}  // namespace aquatof
