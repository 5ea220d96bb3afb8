#include "aquatof/recon/depth_maps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "aquatof/core/error.h"

namespace aquatof {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

template <typename T>
std::string Str(T value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

void CheckImage(const RayDistanceImage& image, const char* what) {
  if (image.width < 0 || image.height < 0 ||
      image.distance.size() != static_cast<std::size_t>(image.width) * image.height)
    throw InputError("", 0, what,
                     "has " + Str(image.distance.size()) + " distances for " + Str(image.width) +
                         " x " + Str(image.height) + " pixels");
}

// x - x is 0 for a finite value and NaN for NaN or an infinity: one test for all three.
bool AllFinite(const Eigen::Vector3f& x) {
  return (x.x() - x.x()) + (x.y() - x.y()) + (x.z() - x.z()) == 0.0f;
}

}  // namespace

void BilateralOptions::Check() const {
  if (radius_px < 1 || radius_px > 10)
    throw InputError("", 0, "bilateral.radius_px",
                     "is " + Str(radius_px) + ", must be in [1, 10] pixels");
  if (!(sigma_space_px > 0) || !std::isfinite(sigma_space_px))
    throw InputError("", 0, "bilateral.sigma_space_px",
                     "is " + Str(sigma_space_px) + ", must be > 0 pixels");
  if (!(sigma_range_m > 0) || !std::isfinite(sigma_range_m))
    throw InputError("", 0, "bilateral.sigma_range_m",
                     "is " + Str(sigma_range_m) + ", must be > 0 metres");
}

void PyramidOptions::Check() const {
  if (levels < 1 || levels > 6)
    throw InputError("", 0, "pyramid.levels", "is " + Str(levels) + ", must be in [1, 6]");
  if (!(block_range_m > 0) || !std::isfinite(block_range_m))
    throw InputError("", 0, "pyramid.block_range_m",
                     "is " + Str(block_range_m) + ", must be > 0 metres");
}

RayDistanceImage BilateralFilter(const RayDistanceImage& image, const BilateralOptions& options) {
  options.Check();
  CheckImage(image, "bilateral input");
  const int r = options.radius_px;
  const int side = 2 * r + 1;
  std::vector<float> spatial(static_cast<std::size_t>(side) * side);
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du)
      spatial[static_cast<std::size_t>(dv + r) * side + (du + r)] = static_cast<float>(
          std::exp(-(du * du + dv * dv) / (2.0 * options.sigma_space_px * options.sigma_space_px)));
  const float range_factor =
      static_cast<float>(1.0 / (2.0 * options.sigma_range_m * options.sigma_range_m));
  // exp(-t) for t = dd^2 / (2 sigma^2) by linear interpolation in a table over [0, 16] (relative
  // error < 1e-6; beyond 16 the weight, < 1.2e-7, is taken as 0): std::exp was most of the time.
  constexpr int kTable = 4096;
  constexpr float kMaxT = 16.0f;
  static const std::vector<float> exp_table = [] {
    std::vector<float> t(kTable + 2);
    for (int i = 0; i <= kTable + 1; ++i)
      t[static_cast<std::size_t>(i)] = static_cast<float>(std::exp(-16.0 * i / kTable));
    return t;
  }();
  const float to_index = kTable / kMaxT;

  RayDistanceImage out{image.width, image.height, std::vector<float>(image.distance.size(), 0.0f)};
  const int w = image.width, h = image.height;
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const int rv = std::min({r, v, h - 1 - v});
      for (int u = 0; u < w; ++u) {
        const float centre = image.at(u, v);
        if (!IsValidDistance(centre)) continue;
        // The window shrinks symmetrically at the image border: a one-sided window would
        // shift a sloped surface by its slope (millimetres per pixel at grazing walls).
        const int ru = std::min({rv, u, w - 1 - u});
        const int v0 = v - ru, v1 = v + ru, u0 = u - ru, u1 = u + ru;
        float sum_w = 0.0f, sum_wd = 0.0f;
        for (int y = v0; y <= v1; ++y) {
          const float* row = image.distance.data() + static_cast<std::size_t>(y) * w;
          const float* kernel = spatial.data() + static_cast<std::size_t>(y - v + r) * side;
          for (int x = u0; x <= u1; ++x) {
            const float d = row[x];
            if (!IsValidDistance(d)) continue;
            const float dd = d - centre;
            const float ti = range_factor * dd * dd * to_index;
            if (!(ti < static_cast<float>(kTable))) continue;
            const int i0 = static_cast<int>(ti);
            const float f = ti - static_cast<float>(i0);
            const float range_weight = exp_table[static_cast<std::size_t>(i0)] +
                                       f * (exp_table[static_cast<std::size_t>(i0) + 1] -
                                            exp_table[static_cast<std::size_t>(i0)]);
            const float weight = kernel[x - u + r] * range_weight;
            sum_w += weight;
            sum_wd += weight * dd;
          }
        }
        // Summing offsets from the centre keeps float precision where distances are similar.
        out.distance[static_cast<std::size_t>(v) * w + u] = centre + sum_wd / sum_w;
      }
    }
  });
  return out;
}

VertexNormalMap ComputeVertexNormals(const ProjectiveModel& model, const RayDistanceImage& image) {
  CheckImage(image, "vertex map input");
  if (image.width != model.width() || image.height != model.height())
    throw InputError("", 0, "vertex map input",
                     "is " + Str(image.width) + " x " + Str(image.height) +
                         " pixels, the camera model " + Str(model.width()) + " x " +
                         Str(model.height()));
  const int w = image.width, h = image.height;
  const Eigen::Vector3f nan3(kNaN, kNaN, kNaN);
  VertexNormalMap map{w, h, std::vector<Eigen::Vector3f>(image.distance.size(), nan3),
                      std::vector<Eigen::Vector3f>(image.distance.size(), nan3)};
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v)
      for (int u = 0; u < w; ++u) {
        const float d = image.at(u, v);
        const MeasurementRay& ray = model.Ray(u, v);
        if (ray.valid && IsValidDistance(d))
          map.vertices[map.index(u, v)] = ray.origin + d * ray.direction;
      }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, h - 1), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v)
      for (int u = 0; u + 1 < w; ++u) {
        const Eigen::Vector3f& p = map.vertices[map.index(u, v)];
        const Eigen::Vector3f& right = map.vertices[map.index(u + 1, v)];
        const Eigen::Vector3f& down = map.vertices[map.index(u, v + 1)];
        if (!AllFinite(p) || !AllFinite(right) || !AllFinite(down)) continue;
        Eigen::Vector3f n = (right - p).cross(down - p);
        const float norm = n.norm();
        if (!(norm > 0.0f)) continue;
        n /= norm;
        if (n.dot(model.Ray(u, v).direction) > 0.0f) n = -n;
        map.normals[map.index(u, v)] = n;
      }
  });
  return map;
}

DownsampledModel::DownsampledModel(const ProjectiveModel& base, int level)
    : base_(base),
      level_(level),
      width_(base.width() >> level),
      height_(base.height() >> level),
      scale_(static_cast<float>(1 << level)) {
  if (level < 1 || level > 10)
    throw InputError("", 0, "pyramid level", "is " + Str(level) + ", must be in [1, 10]");
  rays_.resize(static_cast<std::size_t>(width_) * height_);
  const int bw = base.width(), bh = base.height();
  // Bilinear interpolation of the base rays at a continuous base pixel; false if any of the
  // four rays is invalid or the position is outside the base image.
  auto interpolate = [&](float pu, float pv, MeasurementRay* out) {
    if (!(pu >= 0.0f && pv >= 0.0f && pu <= static_cast<float>(bw - 1) &&
          pv <= static_cast<float>(bh - 1)))
      return false;
    const int u0 = std::min(static_cast<int>(pu), std::max(0, bw - 2));
    const int v0 = std::min(static_cast<int>(pv), std::max(0, bh - 2));
    const int u1 = std::min(u0 + 1, bw - 1), v1 = std::min(v0 + 1, bh - 1);
    const float fu = pu - static_cast<float>(u0), fv = pv - static_cast<float>(v0);
    const MeasurementRay* corners[4] = {&base.Ray(u0, v0), &base.Ray(u1, v0), &base.Ray(u0, v1),
                                        &base.Ray(u1, v1)};
    const float weights[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
    Eigen::Vector3f origin = Eigen::Vector3f::Zero(), direction = Eigen::Vector3f::Zero();
    for (int i = 0; i < 4; ++i) {
      if (!corners[i]->valid) return false;
      origin += weights[i] * corners[i]->origin;
      direction += weights[i] * corners[i]->direction;
    }
    const float norm = direction.norm();
    if (!(norm > 0.0f)) return false;
    out->origin = origin;
    out->direction = direction / norm;
    out->valid = true;
    return true;
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, height_), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v)
      for (int u = 0; u < width_; ++u) {
        const float target_u = (static_cast<float>(u) + 0.5f) * scale_ - 0.5f;
        const float target_v = (static_cast<float>(v) + 0.5f) * scale_ - 0.5f;
        float pu = target_u, pv = target_v;
        MeasurementRay ray, best;
        float best_error = std::numeric_limits<float>::infinity();
        // Interpolation is not exact where rays bend (distortion, refraction): move the
        // interpolation position until the base model projects the ray's point at 1 m onto
        // the target (a fixed-point iteration; converges in one or two steps, then float
        // rounding of ~1e-4 px remains). Invalid if that is not within 0.01 base pixels.
        for (int iteration = 0; iteration < 4; ++iteration) {
          if (!interpolate(pu, pv, &ray)) break;
          float qu = 0, qv = 0, distance = 0;
          if (!base.Project(ray.origin + ray.direction, &qu, &qv, &distance)) break;
          const float eu = target_u - qu, ev = target_v - qv;
          const float error = std::max(std::abs(eu), std::abs(ev));
          if (error < best_error) {
            best_error = error;
            best = ray;
          }
          if (error < 1e-4f) break;
          pu += eu;
          pv += ev;
        }
        best.valid = best_error < 0.01f;
        rays_[static_cast<std::size_t>(v) * width_ + u] = best;
      }
  });
}

bool DownsampledModel::Project(const Eigen::Vector3f& p, float* u, float* v,
                               float* distance) const {
  float bu = 0, bv = 0, d = 0;
  if (!base_.Project(p, &bu, &bv, &d)) return false;
  const float lu = (bu + 0.5f) / scale_ - 0.5f, lv = (bv + 0.5f) / scale_ - 0.5f;
  if (!(lu >= -0.5f && lu < static_cast<float>(width_) - 0.5f && lv >= -0.5f &&
        lv < static_cast<float>(height_) - 0.5f))
    return false;
  *u = lu;
  *v = lv;
  *distance = d;
  return true;
}

void DownsampledModel::ProjectBatch(const float* px, const float* py, const float* pz,
                                    ProjectionBatch* out) const {
  // The base model's batch, rescaled (a power of two: exact in float), within the level's image.
  base_.ProjectBatch(px, py, pz, out);
  const float u_end = static_cast<float>(width_) - 0.5f, v_end = static_cast<float>(height_) - 0.5f;
  for (int k = 0; k < ProjectionBatch::kSize; ++k) {
    const float lu = (out->u[k] + 0.5f) / scale_ - 0.5f, lv = (out->v[k] + 0.5f) / scale_ - 0.5f;
    out->ok[k] = out->ok[k] && lu >= -0.5f && lu < u_end && lv >= -0.5f && lv < v_end;
    out->u[k] = lu;
    out->v[k] = lv;
  }
}

RayDistanceImage DownsampleDistances(const RayDistanceImage& finer, const PyramidOptions& options) {
  options.Check();
  CheckImage(finer, "pyramid input");
  RayDistanceImage out{finer.width / 2, finer.height / 2, {}};
  out.distance.assign(static_cast<std::size_t>(out.width) * out.height, 0.0f);
  const float range = static_cast<float>(options.block_range_m);
  for (int v = 0; v < out.height; ++v)
    for (int u = 0; u < out.width; ++u) {
      const float block[4] = {finer.at(2 * u, 2 * v), finer.at(2 * u + 1, 2 * v),
                              finer.at(2 * u, 2 * v + 1), finer.at(2 * u + 1, 2 * v + 1)};
      float reference = 0.0f;
      for (float d : block)
        if (IsValidDistance(d)) {
          reference = d;
          break;
        }
      if (reference == 0.0f) continue;
      float sum = 0.0f;
      int count = 0;
      for (float d : block)
        if (IsValidDistance(d) && std::abs(d - reference) <= range) {
          sum += d;
          ++count;
        }
      out.distance[static_cast<std::size_t>(v) * out.width + u] = sum / static_cast<float>(count);
    }
  return out;
}

ModelPyramid::ModelPyramid(const ProjectiveModel& base, int levels) : base_(base) {
  if (levels < 1 || levels > 6)
    throw InputError("", 0, "pyramid.levels", "is " + Str(levels) + ", must be in [1, 6]");
  for (int l = 1; l < levels; ++l) coarse_.push_back(std::make_unique<DownsampledModel>(base, l));
}

const ProjectiveModel& ModelPyramid::level(int l) const {
  if (l == 0) return base_;
  return *coarse_.at(static_cast<std::size_t>(l - 1));
}

std::vector<VertexNormalMap> ModelPyramid::ComputeVertexNormals(
    const RayDistanceImage& level0, const PyramidOptions& options) const {
  options.Check();
  if (options.levels != levels())
    throw InputError("", 0, "pyramid.levels",
                     "is " + Str(options.levels) + ", the model pyramid has " + Str(levels()));
  std::vector<VertexNormalMap> maps;
  maps.push_back(aquatof::ComputeVertexNormals(base_, level0));
  RayDistanceImage current = level0;
  for (int l = 1; l < levels(); ++l) {
    current = DownsampleDistances(current, options);
    maps.push_back(aquatof::ComputeVertexNormals(level(l), current));
  }
  return maps;
}

}  // namespace aquatof
