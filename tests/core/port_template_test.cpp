// The templated port optics of core/port_optics.h (what the calibration's Ceres cost functors
// differentiate and fusion's kernels evaluate in float lanes) against the reference FlatPort.
// Oracles: FlatPort::Connect / TraceFrom / normal() for the values (same equations, so agreement to
// rounding, 1e-12); central finite differences of FlatPort::Connect with perturbed options for the
// derivatives that ceres::Jet carries through (fourth-order differences with h = 1e-4 of the
// parameter's scale: truncation O(h^4) and rounding ~1e-12 / h, both far below the 1e-7 relative
// tolerance).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <cmath>
#include <functional>
#include <vector>

#include "aquatof/core/constants.h"
#include "aquatof/core/port.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

using Jet4 = ceres::Jet<double, 4>;  // d/d(air gap, thickness, n_water, tilt_x)

// The unit air direction from the centre of projection that reaches p (FlatPort::Connect's
// dir_air): the axial point, the lifted air-angle sine, the air ray. False if p is not beyond the
// outer face.
template <typename T>
bool ConnectFromCamera(const Eigen::Matrix<T, 3, 1>& p, const PortFrameT<T>& frame,
                       const PortLayersT<T>& layers, Eigen::Matrix<T, 3, 1>* dir) {
  AxialPointT<T> q;
  PortAxialPoint(frame, layers, p.x(), p.y(), p.z(), &q);
  if (!(Value(q.outside_m) > 0.0) || Value(layers.air_gap_m) < 0.0) return false;
  AirRayT<T> a;
  AirRayToPoint(frame, layers, q, SolveAirSineT(layers, q.outside_m, q.rho_m), &a);
  *dir = Eigen::Matrix<T, 3, 1>(a.dx, a.dy, a.dz);
  return true;
}
template <typename T>
PortLayersT<T> Layers(const T& gap, const T& thickness, const T& n_port, const T& n_water) {
  const Housing h = testing::WaterHousing();  // media.h's PMMA group index, water's n_g / n
  return PortLayersFrom(gap, thickness, n_port, n_water, T(h.port.n_group),
                        n_water * T(h.outside.n_group / h.outside.n_phase));
}

// The PMMA port of media.h (testing::WaterHousing) with the given geometry and outside phase
// index (its group index at water's group/phase ratio).
Housing Port(double gap, double thickness, double n_water, double tx, double ty) {
  Housing o = testing::WaterHousing(gap, thickness, Eigen::Vector2d(tx, ty));
  o.outside.n_group = n_water * (o.outside.n_group / o.outside.n_phase);
  o.outside.n_phase = n_water;
  return o;
}
const double kWater = testing::WaterHousing().outside.n_phase;

// Targets in water over the Kinect's field of view (to about 37 degrees off axis under water,
// 53 degrees in air), near and far, on the axis and off it.
std::vector<Eigen::Vector3d> Targets() {
  std::vector<Eigen::Vector3d> out;
  for (double z : {0.02, 0.4, 0.65, 3.0})
    for (double x : {-0.6, -0.35, 0.0, 0.1, 0.5})
      for (double y : {-0.45, 0.0, 0.05, 0.4}) out.emplace_back(x * z, y * z, z);
  return out;
}

struct PortCase {
  double gap, thickness, n_water, tx, ty;
};
const PortCase kCases[] = {
    {0.002, 0.003, kWater, 0.0, 0.0},
    {0.002, 0.003, kWater, 2.0 * kDegToRad, -1.0 * kDegToRad},
    {0.0005, 0.010, 1.01 * kWater, -5.0 * kDegToRad, 3.0 * kDegToRad},  // optically denser water
    {0.006, 0.0, 1.0, 0.5 * kDegToRad, 0.0},                            // in air, no port material
};

TEST(PortTemplate, NormalFromTiltIsTheFlatPortNormal) {
  for (const PortCase& c : kCases) {
    const FlatPort port(Port(c.gap, c.thickness, c.n_water, c.tx, c.ty));
    EXPECT_LT((PortNormalFromTilt(c.tx, c.ty) - port.normal()).norm(), 1e-15);
  }
}

TEST(PortTemplate, ConnectFromCameraMatchesFlatPortConnect) {
  for (const PortCase& c : kCases) {
    const FlatPort port(Port(c.gap, c.thickness, c.n_water, c.tx, c.ty));
    for (const Eigen::Vector3d& p : Targets()) {
      const FlatPort::Connection ref = port.Connect(Eigen::Vector3d::Zero(), p, false);
      Eigen::Vector3d dir;
      const bool ok = ConnectFromCamera(
          p, port.frame(), Layers(c.gap, c.thickness, port.options().port.n_phase, c.n_water),
          &dir);
      ASSERT_EQ(ok, ref.status == RayStatus::kOk) << p.transpose();
      if (!ok) continue;
      EXPECT_LT((dir - ref.dir_air).norm(), 1e-13) << p.transpose();
      // And the ray really reaches the target (the reference's own check).
      const FlatPort::Trace tr = port.TraceFromCamera(dir);
      const Eigen::Vector3d to_target = p - tr.exit_point;
      EXPECT_LT(to_target.cross(tr.direction_out).norm(), 1e-12) << p.transpose();
    }
  }
}

TEST(PortTemplate, PointsInsideTheHousingAreRejected) {
  const Housing o = Port(0.002, 0.003, kWater, 0.0, 0.0);
  const PortFrameT<double> z = PortFrameFromTilt(0.0, 0.0);
  const PortLayersT<double> layers =
      Layers(o.air_gap_m, o.thickness_m, o.port.n_phase, o.outside.n_phase);
  Eigen::Vector3d dir;
  EXPECT_FALSE(ConnectFromCamera(Eigen::Vector3d(0.0, 0.0, 0.004), z, layers, &dir));
  EXPECT_TRUE(ConnectFromCamera(Eigen::Vector3d(0.0, 0.0, 0.0051), z, layers, &dir));
  EXPECT_LT((dir - Eigen::Vector3d::UnitZ()).norm(), 1e-15);  // on the axis: along the normal
}

TEST(PortTemplate, TraceFromCameraMatchesFlatPortTrace) {
  for (const PortCase& c : kCases) {
    const FlatPort port(Port(c.gap, c.thickness, c.n_water, c.tx, c.ty));
    const Housing& o = port.options();
    for (double theta = 0; theta < 80.0 * kDegToRad; theta += 7.0 * kDegToRad)
      for (double phi : {0.0, 1.0, 2.5, 4.0}) {
        const Eigen::Vector3d d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                std::cos(theta));
        const FlatPort::Trace ref = port.TraceFromCamera(d);
        const PortLayersT<double> layers =
            PortLayersFrom(o.air_gap_m, o.thickness_m, o.port.n_phase, o.outside.n_phase,
                           o.port.n_group, o.outside.n_group);
        LayerTraceT<double> tr;
        const bool ok =
            TraceToInnerFaceT(Eigen::Vector3d::Zero().eval(), d, port.normal(), layers, &tr) &&
            TraceThroughPortT(d, port.normal(), layers, &tr);
        ASSERT_EQ(ok, ref.status == RayStatus::kOk);
        if (!ok) continue;
        EXPECT_LT((tr.exit_point - ref.exit_point).norm(), 1e-15);
        EXPECT_LT((tr.direction_out - ref.direction_out).norm(), 1e-14);
        EXPECT_NEAR(tr.group_path_to_exit_m, ref.group_path_to_exit_m, 1e-15);
      }
  }
}

// dir_air of FlatPort::Connect as a function of (air gap, thickness, n_water, tilt_x).
Eigen::Vector3d ReferenceDirection(const PortCase& c, const double q[4], const Eigen::Vector3d& p) {
  const FlatPort port(Port(q[0], q[1], q[2], q[3], c.ty));
  return port.Connect(Eigen::Vector3d::Zero(), p, false).dir_air;
}

TEST(PortTemplate, JetDerivativesMatchFiniteDifferencesOfFlatPort) {
  for (const PortCase& c : kCases) {
    if (c.n_water == 1.0) continue;  // the in-air case has no outside index to differentiate
    const double q0[4] = {c.gap, c.thickness, c.n_water, c.tx};
    const double scale[4] = {0.002, 0.003, 1.0, 0.05};
    const Jet4 gap(c.gap, 0), thickness(c.thickness, 1), n_water(c.n_water, 2), tx(c.tx, 3);
    const Jet4 ty(c.ty), n_port(Port(c.gap, c.thickness, c.n_water, c.tx, c.ty).port.n_phase);
    for (const Eigen::Vector3d& p : Targets()) {
      if (p.z() < 0.1) continue;  // keep the finite differences away from the outer face
      const Eigen::Matrix<Jet4, 3, 1> pj = p.cast<Jet4>();
      Eigen::Matrix<Jet4, 3, 1> dir;
      ASSERT_TRUE(ConnectFromCamera(pj, PortFrameFromTilt(tx, ty),
                                    Layers(gap, thickness, n_port, n_water), &dir));
      for (int k = 0; k < 4; ++k) {
        const double h = 1e-4 * scale[k];
        auto at = [&](double offset) {
          double q[4] = {q0[0], q0[1], q0[2], q0[3]};
          q[k] += offset;
          return ReferenceDirection(c, q, p);
        };
        const Eigen::Vector3d fd = (8.0 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12.0 * h);
        const Eigen::Vector3d jet(dir.x().v[k], dir.y().v[k], dir.z().v[k]);
        EXPECT_LT((jet - fd).norm(), 1e-7 * std::max(1.0, fd.norm()))
            << "parameter " << k << " target " << p.transpose() << ": jet " << jet.transpose()
            << " finite difference " << fd.transpose();
      }
    }
  }
}

}  // namespace
}  // namespace aquatof
