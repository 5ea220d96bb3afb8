#pragma once
// The arithmetic the optics templates (camera.h's lens, port_optics.h's port) are written in, so
// that one equation serves every number type: double (sim, tables, FlatPort), float, a
// first-order dual number such as ceres::Jet (the calibrator's cost functors) and the SIMD lane
// type of fusion's kernels (recon/src/projector_wide.inc, which overloads every function below
// for its lanes; found by argument-dependent lookup). Masks replace branches: a comparison
// returns a mask (bool here, a lane mask there), Select picks per lane, so a template never
// branches on a value. Every function is a single IEEE-754 operation per lane, applied in the
// order written, so a template gives the same bits on every instruction set and a Jet's scalar
// part the same bits as the double instantiation (Div divides a Jet's scalar part exactly,
// where ceres::Jet's operator/ multiplies by a reciprocal).
#include <cmath>
#include <type_traits>

namespace aquatof {

// A forward-mode dual number with scalar part `a` and derivative vector `v` (ceres::Jet's layout).
template <typename T>
concept DualNumber = requires(const T& x) {
  x.a;
  x.v;
};
template <typename T>
concept PlainOrDualNumber = std::is_floating_point_v<T> || DualNumber<T>;

// The double value of a number (the identity for double and float, the scalar part of a Jet):
// what the double solves of the "solve in double, one Newton step in T" lifts start from.
template <typename T>
requires std::is_floating_point_v<T>
double Value(T x) {
  return static_cast<double>(x);
}
template <DualNumber T>
double Value(const T& x) {
  return Value(x.a);
}

template <PlainOrDualNumber T>
T Sqrt(const T& x) {
  using std::sqrt;
  return sqrt(x);
}

// a / b, correctly rounded in the scalar part.
template <typename T>
requires std::is_floating_point_v<T> T Div(T a, T b) {
  return a / b;
}
template <DualNumber T>
T Div(const T& f, const T& g) {
  const auto q = Div(f.a, g.a);
  return T(q, (f.v - q * g.v) / g.a);
}

// Comparisons (of the scalar part, for a Jet): false if either side is NaN.
template <PlainOrDualNumber T>
bool Gt(const T& a, const T& b) {
  return a > b;
}
template <PlainOrDualNumber T>
bool Ge(const T& a, const T& b) {
  return a >= b;
}
template <PlainOrDualNumber T>
bool Lt(const T& a, const T& b) {
  return a < b;
}
template <PlainOrDualNumber T>
bool Le(const T& a, const T& b) {
  return a <= b;
}
inline bool And(bool a, bool b) {
  return a && b;
}
inline bool Or(bool a, bool b) {
  return a || b;
}
inline bool Not(bool a) {
  return !a;
}

// mask ? a : b.
template <PlainOrDualNumber T>
T Select(bool mask, const T& a, const T& b) {
  return mask ? a : b;
}
// a < b ? a : b: b if either is NaN (the SIMD minimum's rule, unlike std::min).
template <PlainOrDualNumber T>
T Min(const T& a, const T& b) {
  return a < b ? a : b;
}

}  // namespace aquatof
