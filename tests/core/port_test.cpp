// The flat-port stack: vector Snell against the scalar law, Fresnel against its closed form,
// the forward projection against tracing, and the beam spreading against a numerical Jacobian.
#include "aquatof/core/port.h"

#include <gtest/gtest.h>

#include <cmath>

#include "aquatof/core/constants.h"
#include "aquatof/core/media.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

Housing WaterPort() {
  Housing o = testing::WaterHousing();
  o.outside.absorption_per_m = 4.2;
  return o;
}

Eigen::Vector3d Dir(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

TEST(Port, VectorSnellConservesTheInvariantAndThePlane) {
  // Oracle: the scalar law n1 sin(t1) = n2 sin(t2), and d_out in the plane of d and the normal.
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  for (double theta : {0.0, 0.2, 0.6, 1.2}) {
    const Eigen::Vector3d d = Dir(theta, 0.7);
    const double eta = 1.0 / 1.49;
    Eigen::Vector3d out;
    ASSERT_TRUE(Refract(d, n, eta, &out));
    const double sin_i = n.cross(d).norm(), sin_t = n.cross(out).norm();
    EXPECT_NEAR(sin_i * 1.0, sin_t * 1.49, 1e-14);
    EXPECT_NEAR(out.norm(), 1.0, 1e-14);
    EXPECT_NEAR(n.cross(d).normalized().dot(out), 0.0, 1e-14);  // coplanar
    EXPECT_GT(n.dot(out), 0.0);
  }
}

TEST(Port, TotalInternalReflectionIsDetected) {
  // Oracle: from water (1.33) into air the critical angle is asin(1/1.33) = 48.75 degrees.
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d out;
  EXPECT_TRUE(Refract(Dir(48.0 * kDegToRad, 0.0), n, 1.33, &out));
  EXPECT_FALSE(Refract(Dir(49.5 * kDegToRad, 0.0), n, 1.33, &out));
}

TEST(Port, NoTotalInternalReflectionForACameraInAir) {
  // Oracle: Snell's invariant n sin = sin(air angle) <= 1 <= n of every layer (physics.md 2).
  const FlatPort port(WaterPort());
  for (double theta = 0; theta < 89.5 * kDegToRad; theta += 0.5 * kDegToRad)
    EXPECT_EQ(port.TraceFromCamera(Dir(theta, 1.0)).status, RayStatus::kOk);
}

TEST(Port, TraceMatchesScalarSnellForAnUntiltedPort) {
  // Oracle: with the normal along z, the exit point and paths follow from the scalar law:
  // lateral offset g tan(a) + t tan(p), group path g / cos(a) + n_g,p t / cos(p).
  const Housing o = WaterPort();
  const FlatPort port(o);
  for (double theta : {0.0, 0.1, 0.4, 0.7}) {
    const FlatPort::Trace tr = port.TraceFromCamera(Dir(theta, 0.3));
    ASSERT_EQ(tr.status, RayStatus::kOk);
    const double sp = std::sin(theta) / o.port.n_phase, so = std::sin(theta) / o.outside.n_phase;
    const double cp = std::sqrt(1 - sp * sp), co = std::sqrt(1 - so * so);
    const double lateral = o.air_gap_m * std::tan(theta) + o.thickness_m * sp / cp;
    EXPECT_NEAR(tr.exit_point.head<2>().norm(), lateral, 1e-15);
    EXPECT_NEAR(tr.exit_point.z(), o.air_gap_m + o.thickness_m, 1e-15);
    EXPECT_NEAR(tr.group_path_to_exit_m,
                o.air_gap_m / std::cos(theta) + o.port.n_group * o.thickness_m / cp, 1e-15);
    EXPECT_NEAR(tr.direction_out.z(), co, 1e-14);
  }
}

TEST(Port, FresnelAtNormalIncidence) {
  // Oracle: R = ((n1 - n2) / (n1 + n2))^2; physics.md quotes 3.8 % air/PMMA, 0.3 % PMMA/water.
  EXPECT_NEAR(1 - FresnelTransmittance(1.0, 1.4835, 1, 1), 0.038, 0.0005);
  EXPECT_NEAR(1 - FresnelTransmittance(1.4835, 1.3278, 1, 1), 0.0031, 0.0002);
  // Energy conservation at oblique incidence: T in (0, 1], and symmetric in direction.
  const double ci = std::cos(0.6), ct = std::sqrt(1 - std::pow(std::sin(0.6) / 1.5, 2));
  EXPECT_NEAR(FresnelTransmittance(1.0, 1.5, ci, ct), FresnelTransmittance(1.5, 1.0, ct, ci),
              1e-15);
}

TEST(Port, ConnectFindsTheRayThroughAPoint) {
  // Oracle: tracing the returned air direction passes through the target point.
  Housing o = WaterPort();
  for (const Eigen::Vector2d& tilt : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.08, -0.05)}) {
    o.tilt_rad = tilt;
    const FlatPort port(o);
    for (const Eigen::Vector3d& origin : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.045, 0, 0)}) {
      for (const Eigen::Vector3d& p :
           {Eigen::Vector3d(0, 0, 0.5), Eigen::Vector3d(0.3, -0.2, 0.4),
            Eigen::Vector3d(-0.6, 0.4, 0.7), Eigen::Vector3d(0.01, 0.0, 0.008)}) {
        const FlatPort::Connection c = port.Connect(origin, p, false);
        ASSERT_EQ(c.status, RayStatus::kOk);
        const Eigen::Vector3d reached =
            c.trace.exit_point + c.outside_length_m * c.trace.direction_out;
        EXPECT_LT((reached - p).norm(), 1e-10);
        EXPECT_NEAR(
            c.group_path_m,
            c.trace.group_path_to_exit_m + o.outside.n_group * (p - c.trace.exit_point).norm(),
            1e-12);
      }
    }
  }
}

TEST(Port, ConnectRejectsPointsInsideTheHousing) {
  const FlatPort port(WaterPort());
  EXPECT_EQ(port.Connect(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 0.004), false).status,
            RayStatus::kPointNotBeyondPort);
}

// Cross-section area per air solid angle by finite differences of two orthogonal perturbations
// of the air direction: |dP/da x dP/db| projected on the ray / |dd/da x dd/db| . d.
double NumericalSpreading(const FlatPort& port, const Eigen::Vector3d& origin,
                          const Eigen::Vector3d& d, double s) {
  const double h = 1e-6;
  const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
  auto end_point = [&](const Eigen::Vector3d& dir) {
    const FlatPort::Trace t = port.TraceFrom(origin, dir.normalized(), false);
    return Eigen::Vector3d(t.exit_point + s * t.direction_out);
  };
  const FlatPort::Trace t0 = port.TraceFrom(origin, d, false);
  const Eigen::Vector3d pa = (end_point(d + h * e1) - end_point(d - h * e1)) / (2 * h);
  const Eigen::Vector3d pb = (end_point(d + h * e2) - end_point(d - h * e2)) / (2 * h);
  return std::abs(pa.cross(pb).dot(t0.direction_out));  // solid angle element is h^2 (unit d)
}

TEST(Port, SpreadingMatchesNumericalJacobian) {
  // Oracle: finite differences of the traced rays (independent of the closed form).
  Housing o = WaterPort();
  o.tilt_rad = Eigen::Vector2d(0.05, -0.1);  // keeps the offset origin behind the inner face
  const FlatPort port(o);
  for (const Eigen::Vector3d& origin : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.04, 0.01, 0)})
    for (double theta : {0.0, 0.3, 0.6})
      for (double s : {0.001, 0.2, 1.0}) {
        const Eigen::Vector3d d = Dir(theta, 0.4);
        const FlatPort::Trace tr = port.TraceFrom(origin, d, false);
        const double expected = NumericalSpreading(port, origin, d, s);
        EXPECT_NEAR(port.Spreading(tr, s), expected, 1e-6 * expected) << theta << " " << s;
      }
}

TEST(Port, SpreadingOfABareCameraInAirIsTheInverseSquareLaw) {
  // Oracle: J = s^2 without a housing in air.
  const FlatPort port = FlatPort::Bare(MediumOptics{});
  const FlatPort::Trace tr = port.TraceFromCamera(Dir(0.5, 0.2));
  EXPECT_NEAR(port.Spreading(tr, 1.7), 1.7 * 1.7, 1e-14);
  EXPECT_DOUBLE_EQ(tr.transmittance, 1.0);
}

TEST(Port, WindowBlocksRaysOutsideIt) {
  // Oracle: geometry: a ray reaches the inner face at lateral offset g tan(a).
  Housing o = WaterPort();
  o.window_width_m = 0.006;
  o.window_height_m = 0.004;
  const FlatPort port(o);
  // tan(a) = 1.4 -> 2.8 mm < 3 mm half width along x: passes; along y (2 mm): blocked.
  EXPECT_EQ(port.TraceFromCamera(Eigen::Vector3d(1.4, 0, 1).normalized()).status, RayStatus::kOk);
  EXPECT_EQ(port.TraceFromCamera(Eigen::Vector3d(0, 1.4, 1).normalized()).status,
            RayStatus::kBlockedByFrame);
  EXPECT_EQ(port.TraceFromCamera(Eigen::Vector3d(1.6, 0, 1).normalized()).status,
            RayStatus::kBlockedByFrame);
}

TEST(Port, OptionsAreChecked) {
  Housing o = WaterPort();
  o.thickness_m = -0.001;
  EXPECT_ANY_THROW(FlatPort{o});
  o = WaterPort();
  o.outside.n_phase = 0.9;
  EXPECT_ANY_THROW(FlatPort{o});
}

}  // namespace
}  // namespace aquatof
