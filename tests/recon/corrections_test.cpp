// The correction stages: the exact inverse against the simulator's ground truth, the thesis's
// corrections against their closed forms (and their residual against the truth), and the
// fusion camera models' projection against their own rays.
#include "aquatof/recon/corrections.h"

#include <gtest/gtest.h>

#include <cmath>

#include "aquatof/recon/refractive_model.h"
#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

struct IdealFrame {
  Scene scene;
  std::unique_ptr<Renderer> renderer;
  RenderedFrame frame;
};

IdealFrame RenderIdeal(const std::vector<std::string>& overrides, bool housing = true) {
  IdealFrame f;
  f.scene = ParseScene(
      std::string("format: aquatof-scene/1\n") +
          (housing ? "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
                   : "") +
          "medium: {kind: water}\n"
          "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, 0.5]}\n"
          "  - asset: builtin:house\n    pose: {translation_m: [0.05, 0.0, 0.45], rotation_deg: "
          "[0, "
          "30, 0]}\n",
      "test.yaml", ".", overrides);
  RenderSettings s;
  s.ideal = true;
  f.renderer = std::make_unique<Renderer>(f.scene, LoadSceneMeshes(f.scene), s);
  f.frame = f.renderer->Render(0, Rigid3{});
  return f;
}

DepthMap DepthOf(const RenderedFrame& f) {
  DepthMap d;
  d.width = f.width;
  d.height = f.height;
  d.z_m = f.depth_m;
  return d;
}

TEST(Corrections, ExactInverseRecoversTheGroundTruth) {
  // Oracle: the simulator's true_x/y/z (the point the pixel-centre ray hits). The ideal EXR depth
  // is float; the inverse must recover the truth to < 0.1 mm at every valid pixel, also
  // for a tilted port with tangential distortion.
  for (const std::vector<std::string>& o :
       {std::vector<std::string>{},
        std::vector<std::string>{"housing.tilt_deg=[2, -3]", "sensor.intrinsics.p1=0.001"}}) {
    const IdealFrame f = RenderIdeal(o);
    const ExactCorrection exact(f.renderer->camera());
    std::vector<Eigen::Vector3f> points;
    exact.Points(DepthOf(f.frame), &points);
    double worst = 0;
    std::size_t valid = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!(f.frame.depth_m[i] > 0)) continue;
      ++valid;
      const Eigen::Vector3f truth(f.frame.true_x[i], f.frame.true_y[i], f.frame.true_z[i]);
      worst = std::max(worst, static_cast<double>((points[i] - truth).norm()));
    }
    EXPECT_GT(valid, points.size() / 2);
    EXPECT_LT(worst, 1e-4);
    RecordProperty("exact_worst_error_m", std::to_string(worst));
  }
}

TEST(Corrections, ThesisCorrectionLeavesMillimetresTowardTheCorners) {
  // Oracle: the same ground truth. The thesis corrections (phase index 1.33, separable angles
  // from the FOV, no lateral correction, pinhole back-projection) are not exact: the residual
  // exceeds 1 mm toward the image corners. The residual map's summary is recorded.
  const IdealFrame f = RenderIdeal({});
  const DepthMap corrected = ThesisRefractionCorrect(
      ThesisTofCorrect(DepthOf(f.frame), ThesisTofOptions{}, testing::WaterHousing(0.002, 0.003)),
      ThesisRefractionOptions{});
  const RefractiveCamera& cam = f.renderer->camera();
  auto residual = [&](int u, int v) {
    const std::size_t i = f.frame.index(u, v);
    const double z = corrected.z_m[i];
    const Eigen::Vector2d xu = cam.Pixel(u, v).xu;  // the in-air calibration (pinhole)
    const Eigen::Vector3d p(z * xu.x(), z * xu.y(), z);
    return (p - Eigen::Vector3d(f.frame.true_x[i], f.frame.true_y[i], f.frame.true_z[i])).norm();
  };
  // Corners of the wall region that is valid (|Z| within the device limits) in this frame.
  double corner = 0;
  for (const auto& [u, v] :
       {std::pair{60, 50}, std::pair{450, 50}, std::pair{60, 370}, std::pair{450, 370}}) {
    ASSERT_GT(f.frame.depth_m[f.frame.index(u, v)], 0) << u << "," << v;
    corner = std::min(corner == 0 ? 1e9 : corner, residual(u, v));
  }
  EXPECT_GT(corner, 1e-3);
  RecordProperty("thesis_residual_centre_m", std::to_string(residual(256, 50)));
  RecordProperty("thesis_residual_corner_min_m", std::to_string(corner));
}

TEST(Corrections, PinholeTofCorrectionRecoversTheRangeToTheHousingsObliquePath) {
  // Oracle: the simulator's true points (ideal frame, float depth). The correction's range is the
  // distance of the true point from the centre of projection up to what a pinhole cannot know:
  // the oblique crossing of the air gap and port off the axis (0.09 mm at the image corner,
  // corrections.h) and the bend of the ray there; near the axis it is exact. Without a housing the
  // camera has one viewpoint and the correction is exact everywhere. Correct() hands fusion that
  // range along the pinhole's ray.
  for (const bool housing : {true, false}) {
    const IdealFrame f = RenderIdeal({}, housing);
    const RefractiveCamera& cam = f.renderer->camera();
    ASSERT_EQ(cam.port().bare(), !housing);
    const PinholeModel pinhole(cam.intrinsics());
    const PinholeTofCorrection tof(cam.intrinsics(), cam.port(), pinhole);
    const DepthMap corrected = tof.Correct(DepthOf(f.frame));
    double worst = 0;
    std::size_t valid = 0;
    for (int v = 0; v < f.frame.height; ++v)
      for (int u = 0; u < f.frame.width; ++u) {
        const std::size_t i = f.frame.index(u, v);
        if (!(f.frame.depth_m[i] > 0)) continue;
        ++valid;
        const double range =
            Eigen::Vector3d(f.frame.true_x[i], f.frame.true_y[i], f.frame.true_z[i]).norm();
        const double r = tof.Range(u, v, f.frame.depth_m[i]);
        worst = std::max(worst, std::abs(r - range));
        if (u == 260 && v == 205) {
          EXPECT_NEAR(r, range, 2e-6);  // next to the principal point
        }
        EXPECT_NEAR(corrected.z_m[i], r * static_cast<double>(pinhole.Ray(u, v).direction.z()),
                    1e-6);
      }
    EXPECT_GT(valid, f.frame.depth_m.size() / 2);
    EXPECT_LT(worst, housing ? 1e-4 : 2e-6) << housing;
    RecordProperty(housing ? "pinhole_tof_worst_m" : "pinhole_tof_bare_worst_m",
                   std::to_string(worst));
  }
}

TEST(Corrections, ThesisTofMatchesItsClosedForm) {
  // Oracle: eqs. 3.12-3.17 by hand with the thesis's stated indices (Perspex 1.49, water 1.33,
  // air 1.00): z' = (z - d_air - 1.49 d_p) / 1.33 + d_air + d_p.
  const ThesisTofOptions o;
  Housing h = testing::WaterHousing(0.002, 0.003);
  EXPECT_NEAR(ThesisTofCorrect(0.67, o, h), (0.67 - 0.002 - 1.49 * 0.003) / 1.33 + 0.005, 1e-12);
  // The housing's indices play no part (the thesis's own are used); a bare sensor has no
  // distances to remove, whatever its record holds.
  h.port.n_phase = h.outside.n_phase = 2.0;
  EXPECT_NEAR(ThesisTofCorrect(0.67, o, h), (0.67 - 0.002 - 1.49 * 0.003) / 1.33 + 0.005, 1e-12);
  h.present = false;
  EXPECT_EQ(ThesisTofCorrect(0.67, o, h), 0.67 / 1.33);
  h.present = true;
  h.air_gap_m = 0;
  h.thickness_m = 0;
  // Table 3.2: actual = 0.75 x measured (to the precision of 1/1.33 = 0.7519).
  for (double z : {0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9})
    EXPECT_NEAR(ThesisTofCorrect(z, o, h), 0.75 * z, 0.002 * z);
  EXPECT_EQ(ThesisTofCorrect(0.0, o, h), 0.0);
}

TEST(Corrections, ThesisRefractionFactorIsOneOnTheAxisAndGrowsOutward) {
  // Oracle: at zero incidence Snell's law changes nothing; off axis the refracted angle is
  // smaller, cos larger, so the factor exceeds 1 and grows with the angle, symmetrically.
  const ThesisRefractionOptions o;
  EXPECT_NEAR(ThesisRefractionFactor(0, 0, 3, 3, o) / ThesisRefractionFactor(2, 2, 3, 3, o), 1.0,
              1e-15);
  EXPECT_NEAR(ThesisRefractionFactor(1, 1, 3, 3, o), 1.0, 1e-15);
  const double edge = ThesisRefractionFactor(0, 211, 512, 423, o);
  const double corner = ThesisRefractionFactor(0, 0, 512, 424, o);
  EXPECT_GT(edge, 1.0);
  EXPECT_GT(corner, edge);
  // Closed form at the horizontal edge: th_a = 35.3 deg, sin(th_w) = sin(th_a) / 1.33.
  const double ta = 35.3 * 3.14159265358979323846 / 180, tw = std::asin(std::sin(ta) / 1.33);
  ThesisRefractionOptions flat = o;
  flat.vertical_fov_deg = 1e-9;
  EXPECT_NEAR(ThesisRefractionFactor(0, 0, 512, 424, flat), std::cos(tw) / std::cos(ta), 1e-9);
}

void CheckModel(const ProjectiveModel& m, double pixel_tol, double distance_tol) {
  // Oracle: the model's own rays: a point at distance d along pixel (u, v)'s ray projects back
  // to (u, v) at distance d.
  double worst_px = 0, worst_d = 0;
  for (int v = 0; v < m.height(); v += 7)
    for (int u = 0; u < m.width(); u += 7) {
      const MeasurementRay& r = m.Ray(u, v);
      if (!r.valid) continue;
      for (float d : {0.2f, 0.6f, 2.0f}) {
        float pu = 0, pv = 0, pd = 0;
        ASSERT_TRUE(m.Project(r.origin + d * r.direction, &pu, &pv, &pd)) << u << "," << v;
        worst_px = std::max(worst_px,
                            std::hypot(static_cast<double>(pu) - u, static_cast<double>(pv) - v));
        worst_d = std::max(worst_d, std::abs(static_cast<double>(pd - d)));
      }
    }
  EXPECT_LT(worst_px, pixel_tol);
  EXPECT_LT(worst_d, distance_tol);
}

TEST(FusionModels, PinholeProjectsItsOwnRays) {
  CheckModel(PinholeModel(Intrinsics::KinectV2()), 1e-3, 1e-6);
}

TEST(FusionModels, RefractiveModelProjectsItsOwnRays) {
  // Tolerances: float storage of rays (1e-7 relative) dominates: 1e-3 px, 1 micrometre.
  for (const Eigen::Vector2d& tilt : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.04, -0.03)}) {
    const RefractiveCamera cam(Intrinsics::KinectV2(),
                               FlatPort(testing::WaterHousing(0.002, 0.003, tilt)));
    CheckModel(RefractiveModel(cam), 1e-3, 1e-6);
  }
}

TEST(FusionModels, RefractiveModelRejectsPointsInsideTheHousingOrOutOfView) {
  const RefractiveCamera cam(Intrinsics::KinectV2(), FlatPort(testing::WaterHousing()));
  const RefractiveModel m(cam);
  float u = 0, v = 0, d = 0;
  EXPECT_FALSE(m.Project(Eigen::Vector3f(0, 0, 0.004f), &u, &v, &d));
  EXPECT_FALSE(m.Project(Eigen::Vector3f(2.0f, 0, 0.5f), &u, &v, &d));
  EXPECT_TRUE(m.Project(Eigen::Vector3f(0, 0, 0.5f), &u, &v, &d));
}

}  // namespace
}  // namespace aquatof
