// Every instantiation of core's optics templates (camera.h's lens, port_optics.h's port) agrees,
// case by case, over random inputs in the Kinect's working range (and on the port axis):
//  - double: an independent oracle per case (OpenCV's projectPoints for the lens; distortion
//    inverting the undistortion; the air-sine equation in closed trigonometric form; the vector
//    trace of FlatPort reaching the forward projection's point; the forward projection of the
//    inverse's point landing on its pixel);
//  - ceres::Jet: its scalar part BIT-IDENTICAL to the double instantiation (number.h's Div rounds
//    a Jet's scalar part as double division does), its derivatives within 1e-6 relative of
//    fourth-order central differences of the double instantiation (step 1e-4 of each input's
//    scale: truncation O(h^4) ~1e-16, rounding and the solves' 1e-16 residuals / h ~1e-12), each
//    derivative times its input's scale compared with the largest such for the same output;
//  - float (what each lane of fusion's kernels computes; tests/recon/projector_kernels_test.cpp
//    checks the lanes against it bit for bit): within 4 eps_f (S + |f|) of double, where
//    S = sum_i |x_i df/dx_i| is the condition of the evaluation with respect to its inputs (from
//    the Jet). To first order, rounding each input to float moves f by at most eps_f / 2 S, and
//    each operation adds eps_f / 2 of its result times that result's condition in f; in these
//    chains no intermediate cancels worse than the inputs do (the air-sine step's F(s) - rho is
//    conditioned as rho is), so the sum stays within a few eps_f (S + |f|). Measured: at most
//    1.6 eps_f (S + |f|) (the test prints each case's worst ratio to the tolerance).
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "aquatof/core/camera.h"
#include "aquatof/core/port.h"
#include "aquatof/core/port_optics.h"
#include "aquatof/core/rigid.h"
#include "aquatof/core/rng.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

constexpr int kMaxInputs = 24;
using Jet = ceres::Jet<double, kMaxInputs>;

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// ---- The cases: inputs -> outputs, in any number type; false where the model is undefined ----

// The lens: (fx, fy, cx, cy, k1, k2, p1, p2, k3, x, y) -> the pixel of undistorted (x, y) and the
// distortion's Jacobian there.
struct LensCase {
  static constexpr const char* kName = "lens";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const LensT<T> k = LensFromBlock(in.data());
    T u, v;
    PixelFromUndistortedT(k, in[9], in[10], &u, &v);
    const Eigen::Matrix<T, 2, 2> j = DistortionJacobianT(k, in[9], in[10]);
    *out = {u, v, j(0, 0), j(0, 1), j(1, 1)};
    return true;
  }
  // OpenCV's Brown-Conrady (projectPoints, same coefficient order) for the pixel; the Jacobian
  // against central differences of the distortion.
  static double Residual(const std::vector<double>& in, const std::vector<double>& out) {
    const cv::Matx33d camera(in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
    const std::vector<double> dist = {in[4], in[5], in[6], in[7], in[8]};
    std::vector<cv::Point2d> px;
    cv::projectPoints(std::vector<cv::Point3d>{{in[9], in[10], 1.0}}, cv::Vec3d(0, 0, 0),
                      cv::Vec3d(0, 0, 0), camera, dist, px);
    const LensT<double> k = LensFromBlock(in.data());
    double worst = std::max(std::abs(px[0].x - out[0]), std::abs(px[0].y - out[1])) / 1e-9;
    const double h = 1e-6;
    double xp, yp, xm, ym, xq, yq, xr, yr;
    DistortT(k, in[9] + h, in[10], &xp, &yp);
    DistortT(k, in[9] - h, in[10], &xm, &ym);
    DistortT(k, in[9], in[10] + h, &xq, &yq);
    DistortT(k, in[9], in[10] - h, &xr, &yr);
    worst = std::max(worst, std::abs((xp - xm) / (2 * h) - out[2]) / 1e-8);
    worst = std::max(worst, std::abs((xq - xr) / (2 * h) - out[3]) / 1e-8);
    worst = std::max(worst, std::abs((yq - yr) / (2 * h) - out[4]) / 1e-8);
    return worst;  // in units of the tolerances: 1e-9 px, 1e-8
  }
  static std::vector<double> Scale(const std::vector<double>&) {
    return {365, 365, 260, 205, 0.1, 0.1, 0.01, 0.01, 0.1, 0.5, 0.5};
  }
};

// The undistortion, solved in double and lifted: (lens, u, v) -> (xu, yu).
struct UndistortCase {
  static constexpr const char* kName = "undistort";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const LensT<T> k = LensFromBlock(in.data());
    T xd, yd, xu, yu;
    DistortedFromPixelT(k, in[9], in[10], &xd, &yd);
    if (!UndistortT(k, xd, yd, &xu, &yu)) return false;
    *out = {xu, yu};
    return true;
  }
  // Distorting the result gives the pixel back (to 1e-9 px).
  static double Residual(const std::vector<double>& in, const std::vector<double>& out) {
    const LensT<double> k = LensFromBlock(in.data());
    double u, v;
    PixelFromUndistortedT(k, out[0], out[1], &u, &v);
    return std::max(std::abs(u - in[9]), std::abs(v - in[10])) / 1e-9;
  }
  static std::vector<double> Scale(const std::vector<double>&) {
    return {365, 365, 260, 205, 0.1, 0.1, 0.01, 0.01, 0.1, 100, 100};
  }
};

// Reported Z <-> path and the air ray: (z, xu, yu) -> (path, Z back, the unit ray).
struct RayCase {
  static constexpr const char* kName = "ray and path";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const T path = PathFromReportedZT(in[0], in[1], in[2]);
    const Vec3<T> d = RayFromUndistortedT(in[1], in[2]);
    *out = {path, ReportedZFromPathT(path, in[1], in[2]), d.x(), d.y(), d.z()};
    return true;
  }
  // The ray is unit and along (xu, yu, 1); Z is the path's component along the optical axis.
  static double Residual(const std::vector<double>& in, const std::vector<double>& o) {
    const Eigen::Vector3d d(o[2], o[3], o[4]);
    return std::max({std::abs(d.norm() - 1), (d - d.z() * Eigen::Vector3d(in[1], in[2], 1)).norm(),
                     std::abs(o[0] * d.z() - in[0]) / in[0], std::abs(o[1] - in[0]) / in[0]}) /
           1e-15;
  }
  static std::vector<double> Scale(const std::vector<double>&) { return {1, 0.5, 0.5}; }
};

// The port frame of a tilt: (tx, ty) -> camera_from_port, row-major.
struct FrameCase {
  static constexpr const char* kName = "port frame";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const PortFrameT<T> f = PortFrameFromTilt(in[0], in[1]);
    out->clear();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out->push_back(f.r[i][j]);
    return true;
  }
  // Ry(ty) Rx(tx) as core/rigid.h composes rotations.
  static double Residual(const std::vector<double>& in, const std::vector<double>& o) {
    const Eigen::Matrix3d r = RotationFromXyzFixed(Eigen::Vector3d(in[0], in[1], 0.0));
    double worst = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(r(i, j) - o[3 * i + j]));
    return worst / 1e-15;
  }
  static std::vector<double> Scale(const std::vector<double>&) { return {0.05, 0.05}; }
};

// The air-angle sine: (g, t, w, rho, n_port, n_out) -> the lifted solve, and one Newton step
// from 1 % off the root.
struct AirSineCase {
  static constexpr const char* kName = "air sine";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const PortLayersT<T> l = PortLayersFrom(in[0], in[1], in[4], in[5], T(1), T(1));
    const T s = SolveAirSineT(l, in[2], in[3]);
    *out = {s, AirSineNewtonStep(l, in[2], in[3], T(1.01) * s)};
    return true;
  }
  // g tan(a) + t tan(p) + w tan(o) = rho with Snell's invariant, in trigonometric form.
  static double Residual(const std::vector<double>& in, const std::vector<double>& o) {
    const double s = o[0];
    const double reach = in[0] * std::tan(std::asin(s)) + in[1] * std::tan(std::asin(s / in[4])) +
                         in[2] * std::tan(std::asin(s / in[5]));
    return std::abs(reach - in[3]) / (1e-14 * in[3]);
  }
  static std::vector<double> Scale(const std::vector<double>& in) {
    return {0.002, 0.003, in[2], std::max(in[3], 0.01), 1, 1};
  }
};

// The inputs of a camera in its housing: lens (9), tilt (2), gap, thickness, n_port, n_out,
// n_port_group, n_out_group (6): 17 values.
constexpr int kHousingInputs = 17;
template <typename T>
RefractiveOpticsT<T> OpticsOf(const std::vector<T>& in) {
  RefractiveOpticsT<T> o;
  o.camera.lens = LensFromBlock(in.data());
  o.frame = PortFrameFromTilt(in[9], in[10]);
  o.layers = PortLayersFrom(in[11], in[12], in[13], in[14], in[15], in[16]);
  return o;
}
FlatPort PortOf(const std::vector<double>& in) {
  Housing o;
  o.tilt_rad = Eigen::Vector2d(in[9], in[10]);
  o.air_gap_m = in[11];
  o.thickness_m = in[12];
  o.port.n_phase = in[13];
  o.outside.n_phase = in[14];
  o.port.n_group = in[15];
  o.outside.n_group = in[16];
  return FlatPort(o);
}
std::vector<double> HousingScale() {
  return {365, 365, 260, 205, 0.1, 0.1, 0.01, 0.01, 0.1, 0.05, 0.05, 0.002, 0.003, 1, 1, 1, 1};
}

// The forward projection: (housing, point) -> pixel and the length in the outside medium.
struct ProjectionCase {
  static constexpr const char* kName = "forward projection";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const RefractiveOpticsT<T> o = OpticsOf(in);
    const T& x = in[kHousingInputs];
    PortProjectionT<T> p;
    ProjectThroughPortT(
        o, x, in[kHousingInputs + 1], in[kHousingInputs + 2],
        [&](const AxialPointT<T>& q) { return SolveAirSineT(o.layers, q.outside_m, q.rho_m); }, &p);
    if (!(Value(p.point.outside_m) > 0.0) || !(Value(p.ray.dz) > 1e-9)) return false;
    *out = {p.u, p.v, p.outside_length_m};
    return true;
  }
  // FlatPort's vector trace (Snell's law at both faces) of the pixel's undistorted ray passes
  // through the point (1e-9 m), at the projection's length past the exit point (1e-9 m).
  static double Residual(const std::vector<double>& in, const std::vector<double>& o) {
    const LensT<double> k = LensFromBlock(in.data());
    double xd, yd, xu, yu;
    DistortedFromPixelT(k, o[0], o[1], &xd, &yd);
    if (!UndistortT(k, xd, yd, &xu, &yu)) return 1e300;
    const FlatPort port = PortOf(in);
    const FlatPort::Trace tr = port.TraceFromCamera(RayFromUndistortedT(xu, yu));
    if (tr.status != RayStatus::kOk) return 1e300;
    const Eigen::Vector3d p(in[17], in[18], in[19]);
    const Eigen::Vector3d to_point = p - tr.exit_point;
    return std::max(to_point.cross(tr.direction_out).norm(), std::abs(to_point.norm() - o[2])) /
           1e-9;
  }
  static std::vector<double> Scale(const std::vector<double>& in) {
    std::vector<double> s = HousingScale();
    for (int i = 0; i < 3; ++i) s.push_back(std::max(0.1, std::abs(in[kHousingInputs + i])));
    return s;
  }
};

// The exact inverse: (housing, u, v, reported Z) -> the camera-frame point
// (RefractiveCamera::PointFromReportedZ's chain).
struct InverseCase {
  static constexpr const char* kName = "inverse";
  template <typename T>
  static bool Eval(const std::vector<T>& in, std::vector<T>* out) {
    const RefractiveOpticsT<T> o = OpticsOf(in);
    T xd, yd, xu, yu;
    DistortedFromPixelT(o.camera.lens, in[kHousingInputs], in[kHousingInputs + 1], &xd, &yd);
    if (!UndistortT(o.camera.lens, xd, yd, &xu, &yu)) return false;
    const T path = PathFromReportedZT(in[kHousingInputs + 2], xu, yu);
    const Vec3<T> d = RayFromUndistortedT(xu, yu);
    const Vec3<T> normal(o.frame.r[0][2], o.frame.r[1][2], o.frame.r[2][2]);
    LayerTraceT<T> tr;
    if (!TraceToInnerFaceT(Vec3<T>::Zero().eval(), d, normal, o.layers, &tr) ||
        !TraceThroughPortT(d, normal, o.layers, &tr))
      return false;
    const Vec3<T> p = PointAtPathT(o.layers, tr, path);
    *out = {p.x(), p.y(), p.z()};
    return true;
  }
  // Projected forward (the double template), the point lands on its pixel (1e-8 px).
  static double Residual(const std::vector<double>& in, const std::vector<double>& o) {
    std::vector<double> fwd = in;
    fwd.resize(kHousingInputs);
    fwd.insert(fwd.end(), o.begin(), o.end());
    std::vector<double> px;
    if (!ProjectionCase::Eval(fwd, &px)) return 1e300;
    return std::max(std::abs(px[0] - in[17]), std::abs(px[1] - in[18])) / 1e-8;
  }
  static std::vector<double> Scale(const std::vector<double>&) {
    std::vector<double> s = HousingScale();
    s.insert(s.end(), {100, 100, 0.5});
    return s;
  }
};

// ---- Inputs ----
std::vector<std::vector<double>> Inputs(const std::string& name) {
  const RandomStream rng(2024, std::hash<std::string>{}(name));
  std::uint64_t n = 0;
  auto uniform = [&](double a, double b) { return a + (b - a) * rng.Uniform(n++); };
  auto lens = [&](std::vector<double>* in) {
    // Around the Kinect v2's (camera.h): the mapping stays one to one over the image.
    *in = {uniform(360, 370),      uniform(360, 370),      uniform(255, 265),
           uniform(200, 210),      uniform(0.08, 0.11),    uniform(-0.29, -0.2),
           uniform(-0.002, 0.002), uniform(-0.002, 0.002), uniform(0.05, 0.12)};
  };
  // media.h's PMMA and the group/phase ratio of its water at 850 nm, 20 C.
  const Housing pmma_water = testing::WaterHousing();
  const double n_port = pmma_water.port.n_phase, n_port_group = pmma_water.port.n_group;
  const double water_group_per_phase = pmma_water.outside.n_group / pmma_water.outside.n_phase;
  auto housing = [&](std::vector<double>* in, bool untilted) {
    lens(in);
    const double n_out = uniform(1.30, 1.345);
    in->insert(in->end(),
               {untilted ? 0.0 : uniform(-0.05, 0.05), untilted ? 0.0 : uniform(-0.05, 0.05),
                uniform(0.0005, 0.008), uniform(0.0, 0.01), n_port, n_out, n_port_group,
                n_out * water_group_per_phase});
  };
  std::vector<std::vector<double>> out;
  for (int i = 0; i < 400; ++i) {
    std::vector<double> in;
    if (name == LensCase::kName) {
      lens(&in);
      in.insert(in.end(), {uniform(-0.7, 0.7), uniform(-0.55, 0.55)});
    } else if (name == UndistortCase::kName) {
      lens(&in);
      in.insert(in.end(), {uniform(0, 511), uniform(0, 423)});
    } else if (name == RayCase::kName) {
      in = {uniform(0.2, 4), uniform(-0.7, 0.7), uniform(-0.55, 0.55)};
    } else if (name == FrameCase::kName) {
      in = {uniform(-0.1, 0.1), uniform(-0.1, 0.1)};
    } else if (name == AirSineCase::kName) {
      const double n_out = uniform(1.0, 1.345), w = uniform(0.01, 4);
      in = {uniform(0.0005, 0.008), uniform(0.0, 0.01), w, w * uniform(0.001, 0.9), n_port, n_out};
    } else if (name == ProjectionCase::kName) {
      housing(&in, i % 10 == 0);
      // In the field of view under water (beyond it the lens folds over); every 20th on the axis
      // of an untilted port (the paraxial limit in the Jet).
      const double z = uniform(0.05, 3);
      const bool axis = i % 20 == 0;
      in.insert(in.end(),
                {axis ? 0.0 : z * uniform(-0.45, 0.45), axis ? 0.0 : z * uniform(-0.35, 0.35), z});
    } else {
      housing(&in, i % 10 == 0);
      in.insert(in.end(), {uniform(20, 490), uniform(20, 400), uniform(0.2, 3)});
    }
    out.push_back(in);
  }
  return out;
}

// ---- The checks, one per number type ----
bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

template <typename Case>
std::vector<double> CentralDifference(const std::vector<double>& in, int i, double h, int k) {
  auto at = [&](double offset) {
    std::vector<double> x = in, y;
    x[static_cast<std::size_t>(i)] += offset;
    EXPECT_TRUE(Case::Eval(x, &y)) << Case::kName << ": a probe left the model's domain";
    return y;
  };
  const std::vector<double> p1 = at(h), m1 = at(-h), p2 = at(2 * h), m2 = at(-2 * h);
  std::vector<double> d(static_cast<std::size_t>(k));
  for (std::size_t j = 0; j < d.size(); ++j)
    d[j] = (8.0 * (p1[j] - m1[j]) - (p2[j] - m2[j])) / (12.0 * h);
  return d;
}

// The outputs as Jets of the inputs.
template <typename Case>
bool EvalJet(const std::vector<double>& in, std::vector<Jet>* out) {
  std::vector<Jet> x;
  for (std::size_t i = 0; i < in.size(); ++i) x.emplace_back(in[i], static_cast<int>(i));
  return Case::Eval(x, out);
}

template <typename T>
class OpticsTyped : public ::testing::Test {};
using NumberTypes = ::testing::Types<double, Jet, float>;
TYPED_TEST_SUITE(OpticsTyped, NumberTypes);

template <typename T, typename Case>
void CheckCase() {
  static_assert(kMaxInputs >= kHousingInputs + 3);
  const std::vector<std::vector<double>> inputs = Inputs(Case::kName);
  int checked = 0;
  double worst = 0;  // in units of the tolerance
  for (const std::vector<double>& in : inputs) {
    std::vector<double> ref;
    const bool ok = Case::Eval(in, &ref);
    if (!ok) continue;
    ++checked;
    if constexpr (std::is_same_v<T, double>) {
      const double r = Case::Residual(in, ref);
      worst = std::max(worst, r);
      ASSERT_LE(r, 1.0) << Case::kName << ": the oracle's residual, in units of its tolerance; "
                        << ::testing::PrintToString(in);
    } else if constexpr (std::is_same_v<T, Jet>) {
      std::vector<Jet> jet;
      ASSERT_TRUE(EvalJet<Case>(in, &jet)) << Case::kName;
      ASSERT_EQ(jet.size(), ref.size());
      for (std::size_t j = 0; j < ref.size(); ++j)
        ASSERT_TRUE(SameBits(jet[j].a, ref[j]))
            << Case::kName << " output " << j << ": Jet " << jet[j].a << " double " << ref[j];
      // Derivatives times each input's scale (the output's change over that scale), against
      // the largest of them for the same output.
      const std::vector<double> scale = Case::Scale(in);
      std::vector<std::vector<double>> fd;
      std::vector<double> largest(ref.size(), 1e-12);
      for (std::size_t i = 0; i < in.size(); ++i) {
        fd.push_back(CentralDifference<Case>(in, static_cast<int>(i), 1e-4 * scale[i],
                                             static_cast<int>(ref.size())));
        for (std::size_t j = 0; j < ref.size(); ++j)
          largest[j] = std::max(largest[j], std::abs(fd[i][j]) * scale[i]);
      }
      for (std::size_t i = 0; i < in.size(); ++i)
        for (std::size_t j = 0; j < ref.size(); ++j) {
          const double d = jet[j].v[static_cast<int>(i)];
          const double err = std::abs(d - fd[i][j]) * scale[i] / (1e-6 * largest[j]);
          worst = std::max(worst, err);
          ASSERT_LE(err, 1.0) << Case::kName << ": d output " << j << " / d input " << i << ": Jet "
                              << d << ", difference " << fd[i][j];
        }
    } else {
      std::vector<float> x(in.begin(), in.end()), y;
      ASSERT_TRUE(Case::Eval(x, &y)) << Case::kName;
      std::vector<Jet> jet;
      ASSERT_TRUE(EvalJet<Case>(in, &jet));
      const double eps = std::numeric_limits<float>::epsilon();
      for (std::size_t j = 0; j < ref.size(); ++j) {
        double condition = 0;  // S = sum_i |x_i df/dx_i|
        for (std::size_t i = 0; i < in.size(); ++i)
          condition += std::abs(in[i] * jet[j].v[static_cast<int>(i)]);
        const double diff = std::abs(static_cast<double>(y[j]) - ref[j]);
        const double err = diff == 0 ? 0 : diff / (4 * eps * (condition + std::abs(ref[j])));
        worst = std::max(worst, err);
        ASSERT_LE(err, 1.0) << Case::kName << " output " << j << ": float " << y[j] << " double "
                            << ref[j] << ", condition " << condition;
      }
    }
  }
  std::printf("%s: %d inputs, worst %.3g of the tolerance\n", Case::kName, checked, worst);
  EXPECT_GT(checked, static_cast<int>(inputs.size()) * 9 / 10) << Case::kName;
}

TYPED_TEST(OpticsTyped, Lens) {
  CheckCase<TypeParam, LensCase>();
  CheckCase<TypeParam, UndistortCase>();
  CheckCase<TypeParam, RayCase>();
}

TYPED_TEST(OpticsTyped, Port) {
  CheckCase<TypeParam, FrameCase>();
  CheckCase<TypeParam, AirSineCase>();
}

TYPED_TEST(OpticsTyped, ForwardProjectionAndInverse) {
  CheckCase<TypeParam, ProjectionCase>();
  CheckCase<TypeParam, InverseCase>();
}

}  // namespace
}  // namespace aquatof
