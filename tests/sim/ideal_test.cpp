// --ideal renders against an independent closed-form computation of the physics.md model:
// OpenCV's undistortion, the scalar Snell law in the plane of incidence, and ray-plane geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "aquatof/core/constants.h"
#include "sim_test_util.h"

namespace aquatof {
namespace {

using testing::MakeRenderer;

struct ClosedForm {
  double reported_z = 0;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  bool ok = false;
};

// The model of physics.md sections 2-3 for one pixel, computed independently of core/:
// d the unit air ray, n the port normal; the tangential direction is preserved and the sines
// follow Snell's invariant; the water ray meets the plane {x : m.x = c}.
ClosedForm Predict(const Eigen::Vector3d& d, const Eigen::Vector3d& n, double gap, double thick,
                   const Housing& o, const Eigen::Vector3d& m, double c) {
  ClosedForm out;
  const double cos_a = n.dot(d);
  const double sin_a = std::sqrt(std::max(0.0, 1 - cos_a * cos_a));
  Eigen::Vector3d tangent = d - cos_a * n;
  if (tangent.norm() > 1e-15) tangent.normalize();
  const double sin_p = sin_a / o.port.n_phase, sin_w = sin_a / o.outside.n_phase;
  const double cos_p = std::sqrt(1 - sin_p * sin_p), cos_w = std::sqrt(1 - sin_w * sin_w);
  const Eigen::Vector3d exit = (gap / cos_a) * d + thick * ((sin_p / cos_p) * tangent + n);
  const Eigen::Vector3d d_w = sin_w * tangent + cos_w * n;
  const double s = (c - m.dot(exit)) / m.dot(d_w);
  if (!(s > 0)) return out;
  const double path = gap / cos_a + o.port.n_group * thick / cos_p + o.outside.n_group * s;
  out.reported_z = path * d.z();  // Z = L / sqrt(xu^2 + yu^2 + 1) and d = (xu, yu, 1) / |.|
  out.point = exit + s * d_w;
  out.ok = true;
  return out;
}

void CheckIdeal(const std::vector<std::string>& overrides, const Eigen::Vector3d& port_normal,
                double min_valid_fraction) {
  const std::string yaml =
      "format: aquatof-scene/1\n"
      "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
      "medium: {kind: water}\n"
      "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, 0.5]}\n";
  RenderSettings settings;
  settings.ideal = true;
  auto sr = MakeRenderer(yaml, overrides, settings);
  const Renderer& r = *sr.renderer;
  const Scene& scene = sr.scene;
  const RenderedFrame f = r.Render(0, Rigid3{});
  // The wall plane: world_from_object maps the object plane z = 0 (normal -z).
  const Rigid3& wfo = scene.objects[0].world_from_object;
  const Eigen::Vector3d m = wfo.rotation * Eigen::Vector3d(0, 0, -1);
  const double c = m.dot(wfo.translation);

  const Intrinsics& k = scene.sensor.intrinsics;
  const cv::Matx33d cam(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Vec<double, 5> dist(k.k1, k.k2, k.p1, k.p2, k.k3);
  std::vector<cv::Point2d> px, und;
  for (int v = 0; v < k.height_px; ++v)
    for (int u = 0; u < k.width_px; ++u) px.emplace_back(u, v);
  cv::undistortPoints(
      px, und, cam, dist, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-15));
  double worst_z = 0, worst_point = 0;
  std::size_t compared = 0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    const int u = static_cast<int>(px[i].x), v = static_cast<int>(px[i].y);
    const Eigen::Vector3d d = Eigen::Vector3d(und[i].x, und[i].y, 1.0).normalized();
    const ClosedForm p = Predict(d, port_normal, scene.housing.air_gap_m, scene.housing.thickness_m,
                                 scene.housing, m, c);
    const std::size_t idx = f.index(u, v);
    ASSERT_TRUE(p.ok);
    // true_x/y/z: the hit of the pixel-centre ray, whatever the device reports.
    worst_point =
        std::max(worst_point,
                 (Eigen::Vector3d(f.true_x[idx], f.true_y[idx], f.true_z[idx]) - p.point).norm());
    const bool in_range = p.reported_z > 0.5 && p.reported_z < 4.5;
    if (!in_range) {
      // Only pixels safely inside the device limits are compared; the limits are tested in core.
      continue;
    }
    ASSERT_GT(f.depth_m[idx], 0) << u << "," << v << " reason " << f.invalid_reason[idx];
    worst_z = std::max(worst_z, std::abs(static_cast<double>(f.depth_m[idx]) - p.reported_z));
    ++compared;
  }
  EXPECT_GT(static_cast<double>(compared) / static_cast<double>(px.size()), min_valid_fraction);
  // Tolerance 0.05 mm (the issue's); float storage of the frame channels contributes ~1e-7 m.
  EXPECT_LT(worst_z, 5e-5);
  EXPECT_LT(worst_point, 5e-5);
}

TEST(IdealRender, PerpendicularPlaneBehindTheDefaultHousing) {
  CheckIdeal({}, Eigen::Vector3d::UnitZ(), 0.95);
}

TEST(IdealRender, TiltedPlaneBehindATiltedPortWithDistortion) {
  // Port tilted 3 deg about x then -2 deg about y; the wall tilted 10 deg about y and 5 about x;
  // the default intrinsics carry radial distortion, and tangential terms are added.
  const Eigen::Vector3d n = (Eigen::AngleAxisd(-2 * kDegToRad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(3 * kDegToRad, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            Eigen::Vector3d::UnitZ();
  CheckIdeal({"housing.tilt_deg=[3, -2]", "objects.0.pose.rotation_deg=[5, 10, 0]",
              "objects.0.pose.translation_m=[0.02, -0.01, 0.55]", "sensor.intrinsics.p1=0.001",
              "sensor.intrinsics.p2=-0.0008"},
             n, 0.9);
}

TEST(IdealRender, ShortcutIsTheDecoder) {
  // Oracle: the full path (correlations, phase decoding, unwrapping), which --raw takes; the
  // --ideal shortcut must report the same Z and amplitude for every pixel.
  const std::string yaml =
      "format: aquatof-scene/1\nhousing: {air_gap_m: 0.002}\nmedium: {kind: water}\n"
      "objects:\n  - asset: builtin:basketball\n    pose: {translation_m: [0, 0, 0.5]}\n"
      "  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, 1.2]}\n";
  RenderSettings fast, full;
  fast.ideal = full.ideal = true;
  full.raw = true;
  auto a = MakeRenderer(yaml, {}, fast);
  auto b = MakeRenderer(yaml, {}, full);
  const RenderedFrame fa = a.renderer->Render(0, Rigid3{}), fb = b.renderer->Render(0, Rigid3{});
  ASSERT_EQ(fa.depth_m.size(), fb.depth_m.size());
  std::size_t valid = 0;
  for (std::size_t i = 0; i < fa.depth_m.size(); ++i) {
    EXPECT_EQ(fa.invalid_reason[i], fb.invalid_reason[i]) << i;
    EXPECT_NEAR(fa.depth_m[i], fb.depth_m[i], 1e-7) << i;
    EXPECT_NEAR(fa.amplitude_dn[i], fb.amplitude_dn[i],
                1e-4 * (1 + static_cast<double>(fb.amplitude_dn[i])))
        << i;
    valid += fa.depth_m[i] > 0;
  }
  EXPECT_GT(valid, fa.depth_m.size() / 2);
}

}  // namespace
}  // namespace aquatof
