// Fusion's batched float projection through the refractive model (recon/src/projectors.h)
// against the model's own Project() (double), seen through the public API: TSDF integration and
// ICP with a RefractiveModel take the fast path; the same model behind a plain ProjectiveModel
// takes the generic one.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "aquatof/recon/depth_maps.h"
#include "aquatof/recon/icp.h"
#include "aquatof/recon/refractive_model.h"
#include "aquatof/recon/tsdf.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

constexpr double kRadius = 0.1;  // the sphere, metres, centred at the world origin

class Forwarding final : public ProjectiveModel {
 public:
  explicit Forwarding(const ProjectiveModel& model) : model_(model) {}
  int width() const override { return model_.width(); }
  int height() const override { return model_.height(); }
  const MeasurementRay& Ray(int u, int v) const override { return model_.Ray(u, v); }
  bool Project(const Eigen::Vector3f& p, float* u, float* v, float* d) const override {
    return model_.Project(p, u, v, d);
  }

 private:
  const ProjectiveModel& model_;
};

RefractiveCamera UnderWater(const Eigen::Vector2d& tilt, double gap_m, double window_m) {
  Housing o = testing::WaterHousing(gap_m, 0.003, tilt);
  o.window_width_m = window_m;
  o.window_height_m = window_m;
  return RefractiveCamera(Intrinsics::KinectV2(), FlatPort(o));
}

// world_from_camera for a camera at `position` looking at the origin.
Rigid3 LookAtOrigin(const Eigen::Vector3d& position) {
  const Eigen::Vector3d z = (-position).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return {Eigen::Quaterniond(r), position};
}

// Distance along each pixel's measurement ray (from its exit point on the port) to the sphere.
std::vector<float> SphereDistances(const ProjectiveModel& model, const Rigid3& world_from_camera) {
  std::vector<float> out(static_cast<std::size_t>(model.width()) * model.height(), 0.0f);
  for (int v = 0; v < model.height(); ++v)
    for (int u = 0; u < model.width(); ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (!ray.valid) continue;
      const Eigen::Vector3d o = world_from_camera * ray.origin.cast<double>();
      const Eigen::Vector3d d =
          (world_from_camera.rotation * ray.direction.cast<double>()).normalized();
      const double b = o.dot(d), disc = b * b - (o.squaredNorm() - kRadius * kRadius);
      if (disc > 0 && -b - std::sqrt(disc) > 0)
        out[static_cast<std::size_t>(v) * model.width() + u] =
            static_cast<float>(-b - std::sqrt(disc));
    }
  return out;
}

// Oracle: the generic path (RefractiveModel::Project in double, through the interface). The
// fast path evaluates the same projection in float, which moves it by ~1e-4 px and the distance
// by ~1e-7 m: another nearest pixel only for voxels that project within that of a pixel
// boundary, a tsdf change far below 1e-5 elsewhere. Allowed: 1 in 1000 observed voxels, as the
// pinhole's fast path (tsdf_test). With and without a tilted port, with a clipping window.
TEST(RefractiveFusion, IntegrationFastPathMatchesTheInterface) {
  for (const Eigen::Vector2d& tilt : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.04, -0.03)}) {
    // The tilted port with a 6 mm gap and a 6.2 mm window: the image corners are clipped.
    const bool clipped = tilt.x() != 0;
    const RefractiveCamera camera =
        UnderWater(tilt, clipped ? 0.006 : 0.002, clipped ? 0.0062 : 0.0);
    const RefractiveModel model(camera);
    const Forwarding generic(model);
    TsdfOptions options;
    options.origin_m = Eigen::Vector3d::Constant(-128.0 / 384.0);
    TsdfVolume fast(options), reference(options);
    for (const Eigen::Vector3d& position :
         {Eigen::Vector3d(0, 0, -0.45), Eigen::Vector3d(0.3, 0.05, -0.33),
          Eigen::Vector3d(-0.2, -0.1, -0.38)}) {
      const Rigid3 pose = LookAtOrigin(position);
      const std::vector<float> frame = SphereDistances(model, pose);
      fast.Integrate(model, frame, pose);
      reference.Integrate(generic, frame, pose);
    }
    ASSERT_EQ(fast.num_allocated_blocks(), reference.num_allocated_blocks());
    long long observed = 0, different = 0;
    for (int z = 72; z < 184; ++z)
      for (int y = 72; y < 184; ++y)
        for (int x = 72; x < 184; ++x) {
          const TsdfVoxel a = fast.voxel(x, y, z), b = reference.voxel(x, y, z);
          if (a.weight == 0 && b.weight == 0) continue;
          ++observed;
          different += a.weight != b.weight || std::abs(a.tsdf - b.tsdf) > 1e-5f;
        }
    std::printf("refractive fast path (tilt %g, %g): %lld of %lld observed voxels differ\n",
                tilt.x(), tilt.y(), different, observed);
    EXPECT_GT(observed, 50000);
    EXPECT_LE(different, observed / 1000);
  }
}

// The corner of three walls in front of the camera (camera frame): planes n . p = offset with
// normals facing the camera; a ray leaves the convex room through the nearest wall ahead.
struct Plane {
  Eigen::Vector3d normal;  // unit, toward the camera
  double offset_m;
};
const std::vector<Plane>& Corner() {
  static const std::vector<Plane> planes = {{Eigen::Vector3d(0.3, 0.1, -1).normalized(), -0.55},
                                            {Eigen::Vector3d(-1, 0.2, -0.4).normalized(), -0.12},
                                            {Eigen::Vector3d(0.1, -1, -0.5).normalized(), -0.1}};
  return planes;
}

// Distances along the model's rays (camera at world_from_camera) to the corner, and the
// world-frame points and normals there.
void RenderCorner(const ProjectiveModel& model, const Rigid3& world_from_camera,
                  RayDistanceImage* distances, VertexNormalMap* world) {
  const int w = model.width(), h = model.height();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  *distances = RayDistanceImage{w, h, std::vector<float>(static_cast<std::size_t>(w) * h, 0.0f)};
  *world = VertexNormalMap{
      w, h,
      std::vector<Eigen::Vector3f>(distances->distance.size(), Eigen::Vector3f(nan, nan, nan)),
      std::vector<Eigen::Vector3f>(distances->distance.size(), Eigen::Vector3f(nan, nan, nan))};
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (!ray.valid) continue;
      const Eigen::Vector3d o = world_from_camera * ray.origin.cast<double>();
      const Eigen::Vector3d d =
          (world_from_camera.rotation * ray.direction.cast<double>()).normalized();
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      for (const Plane& plane : Corner()) {
        const double along = -plane.normal.dot(d);  // > 0: heading into the wall
        if (along <= 1e-9) continue;
        const double t = (plane.normal.dot(o) - plane.offset_m) / along;
        if (t > 0 && t < best) {
          best = t;
          normal = plane.normal;
        }
      }
      if (!std::isfinite(best)) continue;
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      distances->distance[i] = static_cast<float>(best);
      world->vertices[i] = (o + best * d).cast<float>();
      world->normals[i] = normal.cast<float>();
    }
}

// Oracle: the generic path again, for ICP: association projects every frame vertex through the
// model; the fast path (float) may pick another nearest model pixel for a vertex within ~1e-4 px
// of a pixel boundary, which moves the least-squares solution by far less than the 1 um and
// 1e-4 degrees allowed. Both at full resolution and with the model map of pyramid level 1
// (a DownsampledModel over the refractive model).
TEST(RefractiveFusion, IcpFastPathMatchesTheInterface) {
  const RefractiveCamera camera = UnderWater(Eigen::Vector2d(0.04, -0.03), 0.002, 0.0);
  const RefractiveModel model(camera);
  const ModelPyramid pyramid(model, 3);
  const Rigid3 reference;
  Rigid3 truth;
  truth.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, -0.2).normalized()));
  truth.translation = Eigen::Vector3d(0.008, -0.006, 0.01);
  RayDistanceImage frame;
  VertexNormalMap unused;
  RenderCorner(model, truth, &frame, &unused);
  const std::vector<VertexNormalMap> maps = pyramid.ComputeVertexNormals(frame, PyramidOptions{});
  for (int level = 0; level < 2; ++level) {
    const ProjectiveModel& association = pyramid.level(level);
    RayDistanceImage unused_distances;
    VertexNormalMap world;
    RenderCorner(association, reference, &unused_distances, &world);
    const Forwarding generic(association);
    const IcpResult fast =
        TrackFrameToModel(association, maps, world, reference, reference, IcpOptions{});
    const IcpResult slow =
        TrackFrameToModel(generic, maps, world, reference, reference, IcpOptions{});
    ASSERT_FALSE(fast.lost) << fast.reason;
    ASSERT_FALSE(slow.lost) << slow.reason;
    const Rigid3 delta = slow.world_from_camera.Inverse() * fast.world_from_camera;
    EXPECT_LT(delta.translation.norm(), 1e-6) << "level " << level;
    EXPECT_LT(Eigen::AngleAxisd(delta.rotation).angle() * 180 / 3.14159265358979323846, 1e-4)
        << "level " << level;
    // And both found the true pose (exact synthetic data).
    EXPECT_LT((fast.world_from_camera.translation - truth.translation).norm(), 1e-4)
        << "level " << level;
    std::printf("level %d: fast vs generic %.2e m; fast vs truth %.2e m\n", level,
                delta.translation.norm(),
                (fast.world_from_camera.translation - truth.translation).norm());
  }
}

}  // namespace
}  // namespace aquatof
