// The exact correction's per-frame passes (ExactCorrection::Correct / Points / RayDistances, with
// their vectorised path where the CPU has AVX2 and FMA) and the pinhole back-projection of the
// thesis's pipelines, against their definitions evaluated pixel by pixel.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "aquatof/core/camera.h"
#include "aquatof/core/error.h"
#include "aquatof/core/rng.h"
#include "aquatof/recon/corrections.h"
#include "common/housing_util.h"

namespace aquatof {
namespace {

// Same bits, NaN equal to NaN.
bool Same(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

RefractiveCamera MakeCamera(const Eigen::Vector2d& tilt, double window_m) {
  Housing o = testing::WaterHousing(0.006, 0.003, tilt);
  o.window_width_m = window_m;  // with this gap, small enough that corner rays hit the housing
  o.window_height_m = window_m;
  return RefractiveCamera(Intrinsics::KinectV2(), FlatPort(o));
}

// Z per pixel: zeros, values inside the housing (below min_z), NaN, and 0.2 - 4.5 m.
DepthMap RandomDepth(int width, int height, std::uint64_t seed) {
  const RandomStream rng(seed, 0xc0ffee, 0);
  DepthMap d{width, height, std::vector<float>(static_cast<std::size_t>(width) * height)};
  for (std::size_t i = 0; i < d.z_m.size(); ++i) {
    const double pick = rng.Uniform(2 * i);
    const double value = rng.Uniform(2 * i + 1);
    d.z_m[i] = pick < 0.1    ? 0.0f
               : pick < 0.15 ? static_cast<float>(0.004 * value)
               : pick < 0.17 ? std::numeric_limits<float>::quiet_NaN()
                             : static_cast<float>(0.2 + 4.3 * value);
  }
  return d;
}

TEST(ExactCorrection, EveryPassIsOneFloatFmaPerCoordinateOfTheAffineInverse) {
  // Oracle: the definition, pixel by pixel: core's RefractiveCamera::InverseAffine rounded to
  // float, point = fma(Z, slope, origin) for Z > min_z (else NaN) and distance along the water
  // ray = fma(Z, PathFromReportedZ(1, xu) / n_g, -group_path_to_exit / n_g) (else 0). fma is
  // exactly rounded, so the vectorised path must give the same bits; also on one thread and on
  // two, and Correct must equal Points and RayDistances.
  for (const Eigen::Vector2d& tilt : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.04, -0.03)}) {
    const RefractiveCamera camera = MakeCamera(tilt, 0.0062);
    const ExactCorrection exact(camera);
    const DepthMap depth = RandomDepth(camera.width(), camera.height(), 3);
    std::vector<float> distance, distance_only;
    std::vector<Eigen::Vector3f> points, points_only;
    {
      const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      exact.Correct(depth, &distance, &points);
    }
    exact.Points(depth, &points_only);
    exact.RayDistances(depth, &distance_only);
    const double n_group = camera.port().outside().n_group;
    long valid = 0, housing = 0, bad = 0;
    for (int v = 0; v < camera.height(); ++v)
      for (int u = 0; u < camera.width(); ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * camera.width() + u;
        const RefractiveCamera::AffineRay a = camera.InverseAffine(u, v);
        const RefractiveCamera::PixelRay& ray = camera.Pixel(u, v);
        const float z = depth.z_m[i];
        const float min_z =
            a.valid ? static_cast<float>(a.min_z_m) : std::numeric_limits<float>::infinity();
        const bool ok = z > min_z;
        housing += !a.valid;
        valid += ok;
        const float nan = std::numeric_limits<float>::quiet_NaN();
        const float expected_d =
            ok ? std::fma(z, static_cast<float>(PathFromReportedZ(1.0, ray.xu) / n_group),
                          static_cast<float>(-ray.trace.group_path_to_exit_m / n_group))
               : 0.0f;
        Eigen::Vector3f expected_p(nan, nan, nan);
        if (ok)
          for (int k = 0; k < 3; ++k)
            expected_p[k] =
                std::fma(z, static_cast<float>(a.slope[k]), static_cast<float>(a.origin[k]));
        bool same = Same(distance[i], expected_d) && Same(distance_only[i], expected_d);
        for (int k = 0; k < 3; ++k)
          same =
              same && Same(points[i][k], expected_p[k]) && Same(points_only[i][k], expected_p[k]);
        bad += !same;
      }
    EXPECT_GT(valid, static_cast<long>(depth.z_m.size()) / 2);
    EXPECT_GT(housing, 1000);  // the window clips the corners: invalid rays are exercised
    EXPECT_EQ(bad, 0);
  }
}

TEST(ExactCorrection, BackProjectPinholeIsZOverDirectionZ) {
  // Oracle: the definition, pixel by pixel: distance = Z / direction.z along the model's ray
  // (0 where Z <= 0, NaN or the ray is invalid), point = origin + distance * direction (NaN).
  const PinholeModel model(Intrinsics::KinectV2());
  const DepthMap depth = RandomDepth(model.width(), model.height(), 5);
  std::vector<float> distance;
  std::vector<Eigen::Vector3f> points;
  BackProjectPinhole(model, depth, &distance, &points);
  long bad = 0, valid = 0;
  for (int v = 0; v < model.height(); ++v)
    for (int u = 0; u < model.width(); ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * model.width() + u;
      const MeasurementRay& r = model.Ray(u, v);
      const float z = depth.z_m[i];
      if (z > 0 && r.valid) {
        ++valid;
        const float d = z / r.direction.z();
        const Eigen::Vector3f p = r.origin + d * r.direction;
        bad += !(Same(distance[i], d) && Same(points[i].x(), p.x()) && Same(points[i].y(), p.y()) &&
                 Same(points[i].z(), p.z()));
      } else {
        bad += !(distance[i] == 0.0f && std::isnan(points[i].x()) && std::isnan(points[i].y()) &&
                 std::isnan(points[i].z()));
      }
    }
  EXPECT_GT(valid, static_cast<long>(depth.z_m.size()) / 2);
  EXPECT_EQ(bad, 0);
}

TEST(ExactCorrection, RejectsADepthMapOfAnotherSize) {
  const RefractiveCamera camera = MakeCamera(Eigen::Vector2d::Zero(), 0.0);
  const ExactCorrection exact(camera);
  const DepthMap small = RandomDepth(256, 212, 1);
  std::vector<float> distance;
  std::vector<Eigen::Vector3f> points;
  EXPECT_THROW(exact.Correct(small, &distance, &points), InputError);
  EXPECT_THROW(BackProjectPinhole(PinholeModel(Intrinsics::KinectV2()), small, &distance, &points),
               InputError);
}

}  // namespace
}  // namespace aquatof
