#include "aquatof/recon/corrections.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"

namespace aquatof {

DepthMap DepthFromPng(const ImageU16& png, double depth_scale) {
  DepthMap d;
  d.width = png.width;
  d.height = png.height;
  d.z_m.resize(png.pixels.size());
  const double inv = 1.0 / depth_scale;
  for (std::size_t i = 0; i < png.pixels.size(); ++i)
    d.z_m[i] = static_cast<float>(png.pixels[i] * inv);
  return d;
}

namespace {
void RequireIndex(double n, const char* key) {
  if (!(n >= 1.0 && n <= 5.0)) throw InputError("", 0, key, "refractive index must be in [1, 5]");
}
}  // namespace

void ThesisTofOptions::Check() const {
  RequireIndex(n_air, "thesis.tof.n_air");
  RequireIndex(n_perspex, "thesis.tof.n_perspex");
  RequireIndex(n_water, "thesis.tof.n_water");
  if (!(air_gap_m >= 0)) throw InputError("", 0, "thesis.tof.air_gap_m", "must be >= 0");
  if (!(perspex_thickness_m >= 0))
    throw InputError("", 0, "thesis.tof.perspex_thickness_m", "must be >= 0");
}

double ThesisTofCorrect(double z, const ThesisTofOptions& o) {
  if (!(z > 0)) return 0.0;
  // Eq. 3.13/3.14: t_pixel = d_pixel / c_air; t_air = d_air / c_air; t_perspex = d_perspex /
  // c_perspex. Eq. 3.15: t_water = t_pixel - t_air - t_perspex. Eq. 3.16: d_corrected =
  // t_water c_water. Eq. 3.17: d = d_corrected + d_air + d_perspex. In units of c (vacuum):
  const double t_pixel = z * o.n_air;
  const double t_air = o.air_gap_m * o.n_air;
  const double t_perspex = o.perspex_thickness_m * o.n_perspex;
  const double t_water = t_pixel - t_air - t_perspex;
  if (!(t_water > 0)) return 0.0;
  const double d_corrected = t_water / o.n_water;
  return d_corrected + o.air_gap_m + o.perspex_thickness_m;
}

DepthMap ThesisTofCorrect(const DepthMap& depth, const ThesisTofOptions& o) {
  DepthMap out = depth;
  for (float& z : out.z_m) z = static_cast<float>(ThesisTofCorrect(static_cast<double>(z), o));
  return out;
}

void ThesisRefractionOptions::Check() const {
  if (!(horizontal_fov_deg > 0 && horizontal_fov_deg < 180))
    throw InputError("", 0, "thesis.refraction.horizontal_fov_deg", "must be in (0, 180)");
  if (!(vertical_fov_deg > 0 && vertical_fov_deg < 180))
    throw InputError("", 0, "thesis.refraction.vertical_fov_deg", "must be in (0, 180)");
  RequireIndex(n_air, "thesis.refraction.n_air");
  RequireIndex(n_perspex, "thesis.refraction.n_perspex");
  RequireIndex(n_water, "thesis.refraction.n_water");
}

double ThesisRefractionFactor(int u, int v, int width, int height,
                              const ThesisRefractionOptions& o) {
  // Algorithm 1, lines 2-6: incident angles stepped linearly from +FOV/2 to -FOV/2.
  const double theta_air =
      (0.5 * o.horizontal_fov_deg - o.horizontal_fov_deg * u / (width - 1)) * kDegToRad;
  const double phi_air =
      (0.5 * o.vertical_fov_deg - o.vertical_fov_deg * v / (height - 1)) * kDegToRad;
  // Lines 9 and 13: Snell's law on each angle separately, air -> Perspex -> water.
  auto refract = [](double angle, double n1, double n2) {
    return std::asin(n1 / n2 * std::sin(angle));
  };
  const double theta_perspex = refract(theta_air, o.n_air, o.n_perspex);
  const double phi_perspex = refract(phi_air, o.n_air, o.n_perspex);
  const double theta_water = refract(theta_perspex, o.n_perspex, o.n_water);
  const double phi_water = refract(phi_perspex, o.n_perspex, o.n_water);
  // Lines 11, 15, 17: the z projection of the ray length along the refracted angles, relative
  // to that along the incident ones.
  return (std::cos(theta_water) * std::cos(phi_water)) / (std::cos(theta_air) * std::cos(phi_air));
}

DepthMap ThesisRefractionCorrect(const DepthMap& depth, const ThesisRefractionOptions& o) {
  DepthMap out = depth;
  tbb::parallel_for(0, depth.height, [&](int v) {
    for (int u = 0; u < depth.width; ++u) {
      float& z = out.z_m[static_cast<std::size_t>(v) * depth.width + u];
      if (z > 0)
        z = static_cast<float>(static_cast<double>(z) *
                               ThesisRefractionFactor(u, v, depth.width, depth.height, o));
    }
  });
  return out;
}

ExactCorrection::ExactCorrection(const RefractiveCamera& camera)
    : width_(camera.width()), height_(camera.height()) {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  for (auto* t : {&origin_x_, &origin_y_, &origin_z_, &slope_x_, &slope_y_, &slope_z_,
                  &distance_offset_, &distance_slope_, &min_z_})
    t->assign(n, 0.0f);
  const double n_group = camera.port().outside().n_group;
  for (int v = 0; v < height_; ++v)
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
      const RefractiveCamera::AffineRay a = camera.InverseAffine(u, v);
      if (!a.valid) {
        min_z_[i] = std::numeric_limits<float>::infinity();
        continue;
      }
      origin_x_[i] = static_cast<float>(a.origin.x());
      origin_y_[i] = static_cast<float>(a.origin.y());
      origin_z_[i] = static_cast<float>(a.origin.z());
      slope_x_[i] = static_cast<float>(a.slope.x());
      slope_y_[i] = static_cast<float>(a.slope.y());
      slope_z_[i] = static_cast<float>(a.slope.z());
      min_z_[i] = static_cast<float>(a.min_z_m);
      // s = (L - L_exit) / n_g with L = Z / z_per_path (camera.h's conversion).
      const RefractiveCamera::PixelRay& ray = camera.Pixel(u, v);
      distance_slope_[i] = static_cast<float>(PathFromReportedZ(1.0, ray.xu) / n_group);
      distance_offset_[i] = static_cast<float>(-ray.trace.group_path_to_exit_m / n_group);
    }
}

void ExactCorrection::Points(const DepthMap& depth, std::vector<Eigen::Vector3f>* points) const {
  const std::size_t n = depth.z_m.size();
  points->resize(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const float z = depth.z_m[i];
    if (z > min_z_[i]) {
      (*points)[i] = Eigen::Vector3f(std::fma(z, slope_x_[i], origin_x_[i]),
                                     std::fma(z, slope_y_[i], origin_y_[i]),
                                     std::fma(z, slope_z_[i], origin_z_[i]));
    } else {
      (*points)[i] = Eigen::Vector3f(nan, nan, nan);
    }
  }
}

void ExactCorrection::RayDistances(const DepthMap& depth, std::vector<float>* distance) const {
  const std::size_t n = depth.z_m.size();
  distance->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float z = depth.z_m[i];
    (*distance)[i] = z > min_z_[i] ? std::fma(z, distance_slope_[i], distance_offset_[i]) : 0.0f;
  }
}

}  // namespace aquatof
