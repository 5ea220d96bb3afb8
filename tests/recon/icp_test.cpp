// Depth preprocessing (bilateral filter, vertex/normal maps, pyramid) and ICP tracking.
// Oracles: analytic ray-plane intersections through the Kinect v2 pinhole model (with its
// distortion), closed-form properties of the filter kernel, and least-squares error
// propagation for the noisy case.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "aquatof/core/port.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rigid.h"
#include "aquatof/core/rng.h"
#include "aquatof/recon/depth_maps.h"
#include "aquatof/recon/icp.h"
#include "aquatof/recon/projective_model.h"
#include "aquatof/recon/refractive_model.h"
#include "common/housing_util.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A convex room seen from inside: the intersection of half-spaces outward . p <= offset.
// A ray from inside leaves through the first wall it meets (the smallest positive t among walls
// it heads toward); the surface normal there is -outward (it faces the camera).
struct Wall {
  Eigen::Vector3d outward;  // unit
  double offset_m;
};
using Room = std::vector<Wall>;

Room Transformed(const Room& room, const Rigid3& world_from_room) {
  Room out;
  for (const Wall& w : room) {
    const Eigen::Vector3d a = world_from_room.rotation * w.outward;
    out.push_back({a, w.offset_m + a.dot(world_from_room.translation)});
  }
  return out;
}

bool Hit(const Room& room, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t,
         Eigen::Vector3d* normal) {
  *t = std::numeric_limits<double>::infinity();
  for (const Wall& w : room) {
    const double along = w.outward.dot(d);
    if (along <= 1e-12) continue;
    const double tw = (w.offset_m - w.outward.dot(o)) / along;
    if (tw > 0 && tw < *t) {
      *t = tw;
      *normal = -w.outward;
    }
  }
  return std::isfinite(*t);
}

// Analytic ray distances of `room` (world frame) seen from `world_from_camera`, with Gaussian
// noise of `noise_m` (counter-based: pixel i uses normal number i of stream `seed`).
RayDistanceImage RenderDistances(const ProjectiveModel& model, const Room& room,
                                 const Rigid3& world_from_camera, double noise_m = 0,
                                 std::uint64_t seed = 1) {
  RayDistanceImage image{model.width(), model.height(), {}};
  image.distance.assign(static_cast<std::size_t>(image.width) * image.height, 0.0f);
  const RandomStream noise(seed, 7);
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (!ray.valid) continue;
      const Eigen::Vector3d o = world_from_camera * ray.origin.cast<double>();
      const Eigen::Vector3d d = world_from_camera.rotation * ray.direction.cast<double>();
      double t = 0;
      Eigen::Vector3d n;
      if (!Hit(room, o, d, &t, &n)) continue;
      const std::size_t i = static_cast<std::size_t>(v) * image.width + u;
      image.distance[i] = static_cast<float>(t + noise_m * noise.Normal(i));
    }
  return image;
}

// What a perfect raycast of the model would return: world-frame points and analytic normals.
VertexNormalMap RenderModelWorld(const ProjectiveModel& model, const Room& room,
                                 const Rigid3& world_from_camera) {
  const Eigen::Vector3f nan3(kNaN, kNaN, kNaN);
  const std::size_t n = static_cast<std::size_t>(model.width()) * model.height();
  VertexNormalMap map{model.width(), model.height(), std::vector<Eigen::Vector3f>(n, nan3),
                      std::vector<Eigen::Vector3f>(n, nan3)};
  for (int v = 0; v < model.height(); ++v)
    for (int u = 0; u < model.width(); ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (!ray.valid) continue;
      const Eigen::Vector3d o = world_from_camera * ray.origin.cast<double>();
      const Eigen::Vector3d d = world_from_camera.rotation * ray.direction.cast<double>();
      double t = 0;
      Eigen::Vector3d normal;
      if (!Hit(room, o, d, &t, &normal)) continue;
      map.vertices[map.index(u, v)] = (o + t * d).cast<float>();
      map.normals[map.index(u, v)] = normal.cast<float>();
    }
  return map;
}

Rigid3 Pose(const Eigen::Vector3d& axis, double angle_deg, const Eigen::Vector3d& t) {
  return {Eigen::Quaterniond(Eigen::AngleAxisd(angle_deg * kDeg, axis.normalized())), t};
}

double TranslationError(const Rigid3& a, const Rigid3& b) {
  return (a.translation - b.translation).norm();
}
double RotationErrorDeg(const Rigid3& a, const Rigid3& b) {
  return Eigen::AngleAxisd(a.rotation.conjugate() * b.rotation).angle() / kDeg;
}

// Three walls of a room in the reference camera's coordinates (x right, y down, z forward): a
// back wall at z = 2.5 m, a left wall at x = -0.6 m and a floor at y = 0.5 m, each about a
// third of the image: every rotation and translation is constrained.
Room CornerInCamera() {
  return {{Eigen::Vector3d(0, 0, 1), 2.5},
          {Eigen::Vector3d(-1, 0, 0), 0.6},
          {Eigen::Vector3d(0, 1, 0), 0.5}};
}

class IcpTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = std::make_unique<PinholeModel>(Intrinsics{});
    pyramid_ = std::make_unique<ModelPyramid>(*model_, 3);
  }
  static void TearDownTestSuite() {
    pyramid_.reset();
    model_.reset();
  }

  // The reference (model) camera sits somewhere in a world frame that is not its own.
  static Rigid3 ReferencePose() {
    return Pose(Eigen::Vector3d(0.2, 1, 0.1), 30, Eigen::Vector3d(1.0, -0.5, 0.3));
  }
  static Room WorldRoom(const Room& in_camera) { return Transformed(in_camera, ReferencePose()); }

  std::vector<VertexNormalMap> FramePyramid(const RayDistanceImage& distances) const {
    return pyramid_->ComputeVertexNormals(distances, PyramidOptions{});
  }

  IcpResult Track(const Room& world_room, const Rigid3& true_pose, double noise_m, bool filter,
                  const IcpOptions& options = IcpOptions{}) const {
    RayDistanceImage frame = RenderDistances(*model_, world_room, true_pose, noise_m);
    if (filter) frame = BilateralFilter(frame, BilateralOptions{});
    const VertexNormalMap model_world = RenderModelWorld(*model_, world_room, ReferencePose());
    return TrackFrameToModel(*model_, FramePyramid(frame), model_world, ReferencePose(),
                             ReferencePose(), options);
  }

  static std::unique_ptr<PinholeModel> model_;
  static std::unique_ptr<ModelPyramid> pyramid_;
};
std::unique_ptr<PinholeModel> IcpTest::model_;
std::unique_ptr<ModelPyramid> IcpTest::pyramid_;

// True offsets camera_ref_from_camera: up to 2 cm and 2 degrees.
std::vector<Rigid3> Offsets() {
  return {Pose(Eigen::Vector3d(0, 1, 0), 0, Eigen::Vector3d(0.02, 0, 0)),
          Pose(Eigen::Vector3d(0, 1, 0), 2, Eigen::Vector3d::Zero()),
          Pose(Eigen::Vector3d(0.3, 1, -0.2), 2, Eigen::Vector3d(0.012, -0.01, 0.012)),
          Pose(Eigen::Vector3d(1, -0.4, 0.6), 1.5, Eigen::Vector3d(-0.008, 0.006, -0.015))};
}

// Oracle: the frame is rendered analytically at the true pose, so the true pose is the exact
// minimiser (zero residual on every plane). 0.5 mm / 0.05 degree leave room only for
// nearest-pixel association at the creases, which the angle test mostly rejects.
TEST_F(IcpTest, RecoversTruePoseOfRoomCornerWithoutNoise) {
  const Room room = WorldRoom(CornerInCamera());
  for (const Rigid3& offset : Offsets()) {
    const Rigid3 truth = ReferencePose() * offset;
    const IcpResult r = Track(room, truth, 0, false);
    ASSERT_FALSE(r.lost) << r.reason;
    EXPECT_LT(TranslationError(r.world_from_camera, truth), 0.5e-3);
    EXPECT_LT(RotationErrorDeg(r.world_from_camera, truth), 0.05);
    EXPECT_GT(r.inlier_fraction, 0.8);
    EXPECT_LT(r.rms_residual_m, 1e-4);
    EXPECT_LT(r.condition_number, 1e3);
  }
}

// Oracle: least-squares error propagation. With residual noise sigma per point, the
// point-to-plane estimate has covariance sigma^2 (J^T J)^-1, J the rows [(p - o) x n, n] of the
// inliers (o: the camera centre, so the translation block is the camera position's). The
// bilateral filter does not change this: a normalised linear filter keeps sum_i J_i r_i where J
// is smooth, trading lower per-point noise for correlation. sigma = 2 mm (the distance noise;
// its normal component is smaller) is an upper bound. The filter also has a deterministic bias
// (creases, the grazing left wall), measured on the noise-free filtered frame and held to the
// noise-free bound (0.5 mm, 0.05 deg) on its own. The noisy error is then at most that bias plus
// the noise error (triangle inequality), and the noise error is below 6 sigma_total (sigma_total
// = sqrt of the block's trace: P(|e| > 6 sigma) < 1e-8). With ~2e5 points sigma_total is
// ~23 um and ~0.001 deg; with the measured bias (~45 um) the tolerance is ~0.19 mm and ~0.0075 deg.
TEST_F(IcpTest, RecoversTruePoseWithDistanceNoiseWithinDerivedTolerance) {
  const Room room = WorldRoom(CornerInCamera());
  const double sigma_m = 2e-3;
  for (const Rigid3& offset : Offsets()) {
    const Rigid3 truth = ReferencePose() * offset;

    // The predicted standard deviations from the noise-free inliers at the truth.
    const std::vector<VertexNormalMap> clean =
        FramePyramid(RenderDistances(*model_, room, truth, 0));
    const VertexNormalMap model_world = RenderModelWorld(*model_, room, ReferencePose());
    Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
    const Rigid3 reference_from_world = ReferencePose().Inverse();
    for (std::size_t i = 0; i < clean[0].vertices.size(); ++i) {
      if (!std::isfinite(clean[0].normals[i].x())) continue;
      const Eigen::Vector3d p = truth * clean[0].vertices[i].cast<double>();
      float u = 0, v = 0, d = 0;
      if (!model_->Project((reference_from_world * p).cast<float>(), &u, &v, &d)) continue;
      const std::size_t j =
          model_world.index(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
      if (!std::isfinite(model_world.normals[j].x())) continue;
      const Eigen::Vector3d n = model_world.normals[j].cast<double>();
      Eigen::Matrix<double, 6, 1> row;
      row << (p - truth.translation).cross(n), n;
      jtj += row * row.transpose();
    }
    const Eigen::Matrix<double, 6, 6> covariance = sigma_m * sigma_m * jtj.inverse();
    const double sigma_rotation_deg = std::sqrt(covariance.topLeftCorner<3, 3>().trace()) / kDeg;
    const double sigma_translation_m = std::sqrt(covariance.bottomRightCorner<3, 3>().trace());

    const IcpResult biased = Track(room, truth, 0, true);
    ASSERT_FALSE(biased.lost) << biased.reason;
    const double bias_m = TranslationError(biased.world_from_camera, truth);
    const double bias_deg = RotationErrorDeg(biased.world_from_camera, truth);
    EXPECT_LT(bias_m, 0.5e-3);
    EXPECT_LT(bias_deg, 0.05);

    const IcpResult r = Track(room, truth, sigma_m, true);
    ASSERT_FALSE(r.lost) << r.reason;
    EXPECT_LT(TranslationError(r.world_from_camera, truth), bias_m + 6 * sigma_translation_m)
        << "bias " << bias_m << " m, sigma " << sigma_translation_m << " m";
    EXPECT_LT(RotationErrorDeg(r.world_from_camera, truth), bias_deg + 6 * sigma_rotation_deg)
        << "bias " << bias_deg << " deg, sigma " << sigma_rotation_deg << " deg";
    // The residual is the filtered noise, at most sigma / 4.99 = 0.4 mm along the ray (see
    // BilateralFilterReducesNoiseByKernelFactor) and less along the normal.
    EXPECT_LT(r.rms_residual_m, 0.25 * sigma_m);
    EXPECT_GT(r.rms_residual_m, 0.05 * sigma_m);
    EXPECT_GT(r.inlier_fraction, 0.5);
  }
}

// Oracle: a plane constrains only the translation along its normal and the two rotations about
// in-plane axes; the three other directions are exactly in the null space of J^T J.
TEST_F(IcpTest, SinglePlaneIsReportedDegenerate) {
  const Room plane = WorldRoom({{Eigen::Vector3d(0, 0, 1), 2.0}});
  const Rigid3 truth = ReferencePose() * Offsets()[2];
  const IcpResult r = Track(plane, truth, 0, false);
  EXPECT_TRUE(r.lost);
  EXPECT_NE(r.reason.find("degenerate"), std::string::npos) << r.reason;
  EXPECT_EQ(r.world_from_camera.translation, ReferencePose().translation);
  EXPECT_EQ(r.world_from_camera.rotation.coeffs(), ReferencePose().rotation.coeffs());
}

// Oracle: a plane at 54.7 degrees to every wall of the model has no correspondence within the
// 45 degree normal test; an empty frame has no vertices at all.
TEST_F(IcpTest, DifferentSceneAndEmptyFrameAreReportedLost) {
  const Room corner = WorldRoom(CornerInCamera());
  const Room other = WorldRoom({{Eigen::Vector3d(-1, 1, 1).normalized(), 0.8}});
  const VertexNormalMap model_world = RenderModelWorld(*model_, corner, ReferencePose());

  const std::vector<VertexNormalMap> different =
      FramePyramid(RenderDistances(*model_, other, ReferencePose()));
  const IcpResult r = TrackFrameToModel(*model_, different, model_world, ReferencePose(),
                                        ReferencePose(), IcpOptions{});
  EXPECT_TRUE(r.lost);
  EXPECT_NE(r.reason.find("too few inliers"), std::string::npos) << r.reason;

  RayDistanceImage empty{model_->width(), model_->height(), {}};
  empty.distance.assign(static_cast<std::size_t>(empty.width) * empty.height, 0.0f);
  const IcpResult e = TrackFrameToModel(*model_, FramePyramid(empty), model_world, ReferencePose(),
                                        ReferencePose(), IcpOptions{});
  EXPECT_TRUE(e.lost);
  EXPECT_NE(e.reason.find("no valid vertices"), std::string::npos) << e.reason;
}

// Oracle: the true motion is 2 cm (Offsets()[0]); with a 5 mm limit the converged pose is
// rejected as a too large motion and the initial pose returned.
TEST_F(IcpTest, MotionBeyondLimitIsReportedLost) {
  const Room room = WorldRoom(CornerInCamera());
  IcpOptions options;
  options.max_motion_m = 0.005;
  const IcpResult r = Track(room, ReferencePose() * Offsets()[0], 0, false, options);
  EXPECT_TRUE(r.lost);
  EXPECT_NE(r.reason.find("motion too large"), std::string::npos) << r.reason;
  EXPECT_EQ(r.world_from_camera.translation, ReferencePose().translation);
}

// Oracle: per-row partial sums added in row order make the result independent of how TBB
// splits the work, so 1 and 2 threads give the same bits.
TEST_F(IcpTest, ResultIsIndependentOfThreadCount) {
  const Room room = WorldRoom(CornerInCamera());
  const Rigid3 truth = ReferencePose() * Offsets()[2];
  IcpResult one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = Track(room, truth, 2e-3, true);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = Track(room, truth, 2e-3, true);
  }
  ASSERT_FALSE(one.lost) << one.reason;
  EXPECT_EQ(one.world_from_camera.rotation.coeffs(), two.world_from_camera.rotation.coeffs());
  EXPECT_EQ(one.world_from_camera.translation, two.world_from_camera.translation);
  EXPECT_EQ(one.rms_residual_m, two.rms_residual_m);
  EXPECT_EQ(one.inliers, two.inliers);
  EXPECT_EQ(one.iterations, two.iterations);
}

// Oracle: the range kernel. A neighbour 10 cm away weighs exp(-0.1^2 / (2 0.03^2)) = 0.0039
// of a neighbour on the same plane, and at most 10 of the 25 window pixels are across the step:
// a shift of at most 0.1 m * 10 * 0.0039 / (15 * exp(-8 / 32) + 10 * 0.0039) ~ 0.34 mm < 1 mm.
TEST_F(IcpTest, BilateralFilterPreservesDepthStep) {
  // Planes z = 1.0 m (left half of the image) and z = 1.1 m (right half).
  RayDistanceImage image{model_->width(), model_->height(), {}};
  image.distance.assign(static_cast<std::size_t>(image.width) * image.height, 0.0f);
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) {
      const MeasurementRay& ray = model_->Ray(u, v);
      const float z = u < image.width / 2 ? 1.0f : 1.1f;
      image.distance[static_cast<std::size_t>(v) * image.width + u] = z / ray.direction.z();
    }
  const RayDistanceImage filtered = BilateralFilter(image, BilateralOptions{});
  double worst_m = 0;
  for (std::size_t i = 0; i < image.distance.size(); ++i)
    worst_m = std::max(worst_m, std::abs(static_cast<double>(filtered.distance[i]) -
                                         static_cast<double>(image.distance[i])));
  EXPECT_LT(worst_m, 1e-3);
  EXPECT_GT(worst_m, 1e-4);  // the step does leak a little, as the kernel predicts
}

// Oracle: on a flat region with noise far below sigma_range the range weights are ~1 (mean
// 1 - 2 sigma^2 / (2 sigma_range^2) = 0.996), so the filter is the normalised spatial kernel w
// and the noise std falls by sum(w) / sqrt(sum(w^2)) (4.99 for radius 2, sigma_space 4 px).
// Tolerance 3 %: six standard errors of a std estimated from 2e5 correlated samples (the 5x5
// kernel's squared autocorrelation sums to ~11.6, so ~1.9e4 effective samples, 0.5 %).
TEST_F(IcpTest, BilateralFilterReducesNoiseByKernelFactor) {
  const BilateralOptions options;
  double sum_w = 0, sum_w2 = 0;
  for (int dv = -options.radius_px; dv <= options.radius_px; ++dv)
    for (int du = -options.radius_px; du <= options.radius_px; ++du) {
      const double w =
          std::exp(-(du * du + dv * dv) / (2 * options.sigma_space_px * options.sigma_space_px));
      sum_w += w;
      sum_w2 += w * w;
    }
  const double factor = sum_w / std::sqrt(sum_w2);
  EXPECT_NEAR(factor, 4.99, 0.01);

  const double sigma_m = 2e-3;
  RayDistanceImage image{512, 424, {}};
  const RandomStream noise(3, 1);
  for (std::size_t i = 0; i < 512u * 424u; ++i)
    image.distance.push_back(static_cast<float>(1.5 + sigma_m * noise.Normal(i)));
  const RayDistanceImage filtered = BilateralFilter(image, options);
  double sum = 0, sum2 = 0;
  long n = 0;
  for (int v = options.radius_px; v < image.height - options.radius_px; ++v)
    for (int u = options.radius_px; u < image.width - options.radius_px; ++u) {
      const double d = static_cast<double>(filtered.at(u, v)) - 1.5;
      sum += d;
      sum2 += d * d;
      ++n;
    }
  const double mean = sum / static_cast<double>(n);
  const double std_m = std::sqrt(sum2 / static_cast<double>(n) - mean * mean);
  EXPECT_NEAR(std_m, sigma_m / factor, 0.03 * sigma_m / factor);
}

// Oracle: invalid pixels neither take part nor get filled.
TEST_F(IcpTest, BilateralFilterIgnoresInvalidPixels) {
  RayDistanceImage image{8, 8, std::vector<float>(64, 2.0f)};
  image.distance[3 * 8 + 3] = 0.0f;
  image.distance[4 * 8 + 4] = 0.0f;
  const RayDistanceImage filtered = BilateralFilter(image, BilateralOptions{});
  for (std::size_t i = 0; i < 64; ++i) {
    if (image.distance[i] == 0.0f)
      EXPECT_EQ(filtered.distance[i], 0.0f);
    else
      EXPECT_EQ(filtered.distance[i], 2.0f);
  }
}

// Oracle: the analytic plane n . p = h (n = (0.3, -0.2, -1) normalised, facing the camera),
// intersected with every pixel ray of the distorted pinhole.
TEST_F(IcpTest, VertexNormalsOfPlaneMatchAnalyticNormal) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.2, -1).normalized();
  const Room plane = {{-normal, 1.8}};  // outward = -normal: -normal . p <= 1.8
  const RayDistanceImage distances = RenderDistances(*model_, plane, Rigid3{});
  const VertexNormalMap map = ComputeVertexNormals(*model_, distances);
  ASSERT_EQ(map.width, 512);
  ASSERT_EQ(map.height, 424);
  double worst_deg = 0, worst_plane_m = 0;
  long with_normal = 0;
  for (std::size_t i = 0; i < map.vertices.size(); ++i) {
    if (distances.distance[i] == 0.0f) continue;
    worst_plane_m =
        std::max(worst_plane_m, std::abs(-normal.dot(map.vertices[i].cast<double>()) - 1.8));
    if (!std::isfinite(map.normals[i].x())) continue;
    ++with_normal;
    const double c = std::clamp(map.normals[i].cast<double>().dot(normal), -1.0, 1.0);
    worst_deg = std::max(worst_deg, std::acos(c) / kDeg);
  }
  EXPECT_EQ(with_normal, 511L * 423L);  // all but the last column and row
  EXPECT_LT(worst_deg, 0.1);
  EXPECT_LT(worst_plane_m, 1e-5);
  EXPECT_TRUE(std::isnan(map.normals[map.index(511, 10)].x()));
}

// Oracles: sizes halve (rounded down); a coarse ray is the base ray of its centre position, so
// projecting its point at 1.5 m gives back the pixel and 1.5 m; on a plane, averaging the
// block's distances lands on the plane to second order (< 0.1 mm here); with holes, a coarse
// distance is an average of valid finer distances (within their range, never pulled toward 0)
// and is invalid only where the whole block is.
TEST_F(IcpTest, PyramidHalvesSizesAndKeepsValidDistances) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.2, -1).normalized();
  const Room plane = {{-normal, 1.8}};
  const RayDistanceImage full = RenderDistances(*model_, plane, Rigid3{});
  const PyramidOptions options;
  const std::vector<VertexNormalMap> maps = pyramid_->ComputeVertexNormals(full, options);
  ASSERT_EQ(maps.size(), 3u);
  const int widths[3] = {512, 256, 128}, heights[3] = {424, 212, 106};
  for (int l = 0; l < 3; ++l) {
    const ProjectiveModel& level = pyramid_->level(l);
    EXPECT_EQ(level.width(), widths[l]);
    EXPECT_EQ(level.height(), heights[l]);
    EXPECT_EQ(maps[static_cast<std::size_t>(l)].width, widths[l]);
    EXPECT_EQ(maps[static_cast<std::size_t>(l)].height, heights[l]);
    double worst_px = 0, worst_distance_m = 0, worst_plane_m = 0;
    for (int v = 0; v < level.height(); ++v)
      for (int u = 0; u < level.width(); ++u) {
        const MeasurementRay& ray = level.Ray(u, v);
        ASSERT_TRUE(ray.valid) << l << " " << u << " " << v;
        float pu = 0, pv = 0, d = 0;
        ASSERT_TRUE(level.Project(ray.origin + 1.5f * ray.direction, &pu, &pv, &d));
        worst_px = std::max({worst_px, std::abs(static_cast<double>(pu) - u),
                             std::abs(static_cast<double>(pv) - v)});
        worst_distance_m = std::max(worst_distance_m, std::abs(static_cast<double>(d) - 1.5));
        const Eigen::Vector3f& p = maps[static_cast<std::size_t>(l)]
                                       .vertices[static_cast<std::size_t>(v) * level.width() + u];
        worst_plane_m = std::max(worst_plane_m, std::abs(-normal.dot(p.cast<double>()) - 1.8));
      }
    EXPECT_LT(worst_px, 2e-3) << "level " << l;
    EXPECT_LT(worst_distance_m, 1e-5) << "level " << l;
    EXPECT_LT(worst_plane_m, 1e-4) << "level " << l;
  }

  // Holes: 40 % of the pixels invalid.
  RayDistanceImage holes = full;
  const RandomStream drop(5, 2);
  for (std::size_t i = 0; i < holes.distance.size(); ++i)
    if (drop.Uniform(i) < 0.4) holes.distance[i] = 0.0f;
  const RayDistanceImage half = DownsampleDistances(holes, options);
  ASSERT_EQ(half.width, 256);
  ASSERT_EQ(half.height, 212);
  long valid = 0;
  for (int v = 0; v < half.height; ++v)
    for (int u = 0; u < half.width; ++u) {
      float lo = 1e30f, hi = 0.0f;
      for (int dv = 0; dv < 2; ++dv)
        for (int du = 0; du < 2; ++du) {
          const float d = holes.at(2 * u + du, 2 * v + dv);
          if (d > 0.0f) {
            lo = std::min(lo, d);
            hi = std::max(hi, d);
          }
        }
      const float d = half.at(u, v);
      if (hi == 0.0f) {
        EXPECT_EQ(d, 0.0f);
        continue;
      }
      ++valid;
      EXPECT_GE(d, lo - 1e-6f);
      EXPECT_LE(d, hi + 1e-6f);
    }
  EXPECT_GT(valid, 0.95 * 256 * 212);  // 1 - 0.4^4 = 97.4 % of the blocks have a valid pixel

  // Odd sizes round down.
  const RayDistanceImage odd{5, 3, std::vector<float>(15, 1.0f)};
  const RayDistanceImage odd_half = DownsampleDistances(odd, options);
  EXPECT_EQ(odd_half.width, 2);
  EXPECT_EQ(odd_half.height, 1);
}

// Oracles: the refractive camera's own forward model (its Project) and the analytic
// intersection of its rays - which start on the port, not at the camera origin - with a plane.
// Nothing in the pyramid may assume a pinhole. Tolerances as for the pinhole above (float
// storage of rays: ~1e-4 px); normals at level 0 within 0.1 degree.
// The Kinect v2 behind a slightly tilted PMMA port in water.
RefractiveCamera UnderWaterCamera() {
  const Housing o = testing::WaterHousing(0.002, 0.003, Eigen::Vector2d(0.04, -0.03));
  return RefractiveCamera(Intrinsics::KinectV2(), FlatPort(o));
}

TEST(DepthMapsRefractiveTest, PyramidOfRefractiveCameraIsConsistent) {
  const RefractiveCamera camera = UnderWaterCamera();
  const RefractiveModel model(camera);
  const ModelPyramid pyramid(model, 3);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.2, -1).normalized();
  const Room plane = {{-normal, 1.8}};
  const RayDistanceImage full = RenderDistances(model, plane, Rigid3{});
  const std::vector<VertexNormalMap> maps = pyramid.ComputeVertexNormals(full, PyramidOptions{});
  for (int l = 0; l < 3; ++l) {
    const ProjectiveModel& level = pyramid.level(l);
    const VertexNormalMap& map = maps[static_cast<std::size_t>(l)];
    double worst_px = 0, worst_distance_m = 0, worst_plane_m = 0, worst_normal_deg = 0;
    double min_origin_m = 1e9;
    long valid = 0;
    for (int v = 0; v < level.height(); ++v)
      for (int u = 0; u < level.width(); ++u) {
        const MeasurementRay& ray = level.Ray(u, v);
        if (!ray.valid) continue;
        ++valid;
        min_origin_m = std::min(min_origin_m, static_cast<double>(ray.origin.norm()));
        for (float d : {0.6f, 2.0f}) {
          float pu = 0, pv = 0, pd = 0;
          ASSERT_TRUE(level.Project(ray.origin + d * ray.direction, &pu, &pv, &pd));
          worst_px = std::max({worst_px, std::abs(static_cast<double>(pu) - u),
                               std::abs(static_cast<double>(pv) - v)});
          worst_distance_m = std::max(worst_distance_m, static_cast<double>(std::abs(pd - d)));
        }
        const std::size_t i = map.index(u, v);
        if (!std::isfinite(map.vertices[i].x())) continue;
        worst_plane_m =
            std::max(worst_plane_m, std::abs(-normal.dot(map.vertices[i].cast<double>()) - 1.8));
        if (l == 0 && std::isfinite(map.normals[i].x()))
          worst_normal_deg = std::max(
              worst_normal_deg,
              std::acos(std::clamp(map.normals[i].cast<double>().dot(normal), -1.0, 1.0)) / kDeg);
      }
    EXPECT_GT(valid, 0.99 * level.width() * level.height()) << "level " << l;
    EXPECT_GT(min_origin_m, 1e-3) << "level " << l;  // rays start on the port
    EXPECT_LT(worst_px, 2e-3) << "level " << l;
    EXPECT_LT(worst_distance_m, 1e-5) << "level " << l;
    EXPECT_LT(worst_plane_m, l == 0 ? 1e-5 : 1e-4) << "level " << l;
    if (l == 0) {
      EXPECT_LT(worst_normal_deg, 0.1);
    }
  }
}

// Oracle: as RecoversTruePoseOfRoomCornerWithoutNoise, through the refractive camera: the
// frame and the model are exact ray-plane intersections of its rays, so the true pose is the
// exact minimiser whatever the rays' origins.
TEST(DepthMapsRefractiveTest, IcpTracksThroughRefractiveCamera) {
  const RefractiveCamera camera = UnderWaterCamera();
  const RefractiveModel model(camera);
  const ModelPyramid pyramid(model, 3);
  const Rigid3 reference = Pose(Eigen::Vector3d(0.2, 1, 0.1), 30, Eigen::Vector3d(1, -0.5, 0.3));
  const Room room = Transformed(CornerInCamera(), reference);
  const Rigid3 truth =
      reference * Pose(Eigen::Vector3d(0.3, 1, -0.2), 2, Eigen::Vector3d(0.012, -0.01, 0.012));
  const IcpResult r = TrackFrameToModel(
      model, pyramid.ComputeVertexNormals(RenderDistances(model, room, truth), PyramidOptions{}),
      RenderModelWorld(model, room, reference), reference, reference, IcpOptions{});
  ASSERT_FALSE(r.lost) << r.reason;
  EXPECT_LT(TranslationError(r.world_from_camera, truth), 0.5e-3);
  EXPECT_LT(RotationErrorDeg(r.world_from_camera, truth), 0.05);
}

// Oracle: the conventions (section 1): the error names the key and the offending value.
TEST(DepthMapsOptionsTest, CheckNamesTheKey) {
  using aquatof::testing::ErrorOf;
  BilateralOptions b;
  b.radius_px = 0;
  EXPECT_NE(ErrorOf([&] { b.Check(); }).find("bilateral.radius_px: is 0"), std::string::npos);
  b = BilateralOptions{};
  b.sigma_space_px = -1;
  EXPECT_NE(ErrorOf([&] { b.Check(); }).find("bilateral.sigma_space_px: is -1"), std::string::npos);
  b = BilateralOptions{};
  b.sigma_range_m = 0;
  EXPECT_NE(ErrorOf([&] { b.Check(); }).find("bilateral.sigma_range_m: is 0"), std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              BilateralFilter(RayDistanceImage{2, 2, {1.0f}}, BilateralOptions{});
            }).find("bilateral input"),
            std::string::npos);

  PyramidOptions p;
  p.levels = 0;
  EXPECT_NE(ErrorOf([&] { p.Check(); }).find("pyramid.levels: is 0"), std::string::npos);
  p = PyramidOptions{};
  p.block_range_m = -0.1;
  EXPECT_NE(ErrorOf([&] { p.Check(); }).find("pyramid.block_range_m: is -0.1"), std::string::npos);

  const struct {
    void (*set)(IcpOptions*);
    const char* expected;
  } cases[] = {
      {[](IcpOptions* o) { o->levels = 4; }, "icp.levels: is 4"},
      {[](IcpOptions* o) { o->iterations[1] = -1; }, "icp.iterations: is -1 at level 1"},
      {[](IcpOptions* o) {
         o->iterations = {0, 0, 0};
       },
       "icp.iterations"},
      {[](IcpOptions* o) { o->max_distance_m = 0; }, "icp.max_distance_m: is 0"},
      {[](IcpOptions* o) { o->max_angle_deg = 95; }, "icp.max_angle_deg: is 95"},
      {[](IcpOptions* o) { o->min_inlier_fraction = 1.5; }, "icp.min_inlier_fraction: is 1.5"},
      {[](IcpOptions* o) { o->max_residual_m = -1; }, "icp.max_residual_m: is -1"},
      {[](IcpOptions* o) { o->max_motion_m = 0; }, "icp.max_motion_m: is 0"},
      {[](IcpOptions* o) { o->max_rotation_deg = 0; }, "icp.max_rotation_deg: is 0"},
      {[](IcpOptions* o) { o->max_condition_number = 0.5; }, "icp.max_condition_number: is 0.5"},
      {[](IcpOptions* o) { o->convergence_m = -1; }, "icp.convergence_m: is -1"},
  };
  for (const auto& c : cases) {
    IcpOptions o;
    c.set(&o);
    EXPECT_NE(ErrorOf([&] { o.Check(); }).find(c.expected), std::string::npos) << c.expected;
  }
  EXPECT_EQ(ErrorOf([] { IcpOptions{}.Check(); }), "no error");
}

}  // namespace
}  // namespace aquatof
