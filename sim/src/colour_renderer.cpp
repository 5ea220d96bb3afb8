#include "aquatof/sim/colour_renderer.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"
#include "aquatof/core/media.h"
#include "embree_errors.h"
#include "embree_rays.h"
#include "embree_scene.h"
#include "random_streams.h"

namespace aquatof {
namespace {

using embree::Hit;
using embree::Intersect;
using embree::kMaxRayDistance_m;
using embree::Occluded;

// Rays leave a surface this far along its normal (Embree traces in float).
constexpr double kSurfaceOffset_m = 1e-5;
// A point is seen by the colour camera if its ray's first hit is within this of it.
constexpr double kVisibilityTolerance_m = 1e-3;

std::uint8_t* Pixel(RgbImage* img, int u, int v) {
  return &img->pixels[3 * (static_cast<std::size_t>(v) * static_cast<std::size_t>(img->width) +
                           static_cast<std::size_t>(u))];
}

Eigen::Vector3d BandAverages(double (*fn)(double)) {
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = BandAverage([&](double l) { return fn(l); }, kColourBands[k]);
  return v;
}

}  // namespace

ColourWater ResolveColourWater(const Scene& scene) {
  ColourWater w;
  const ColourDescription& c = scene.colour;
  if (scene.medium.kind == "air") {
    w.source = "air: no attenuation";
    if (c.absorption_per_m) w.absorption_per_m = *c.absorption_per_m;
    if (c.scattering_per_m) w.scattering_per_m = *c.scattering_per_m;
    w.attenuation_per_m = w.absorption_per_m + w.scattering_per_m;
    w.daylight_attenuation_per_m = w.attenuation_per_m;
    return w;
  }
  // Turbidity given at the sensor's wavelength, scaled as lambda^-1 to each band.
  const double b_ref = scene.housing.outside.scattering_per_m, l_ref = scene.sensor.wavelength_m;
  Eigen::Vector3d turbidity;
  for (int k = 0; k < 3; ++k)
    turbidity[k] = BandAverage([&](double l) { return b_ref * l_ref / l; }, kColourBands[k]);
  const Eigen::Vector3d molecular = BandAverages(&MolecularScatteringSeawater_per_m);
  w.scattering_per_m = c.scattering_per_m.value_or(molecular + turbidity);
  if (c.water.rfind("jerlov_", 0) == 0) {
    JerlovType type = JerlovType::kI;
    JerlovTypeFromString(c.water.substr(7), &type);
    for (int k = 0; k < 3; ++k)
      w.daylight_attenuation_per_m[k] = BandAverage(
          [&](double l) { return JerlovDiffuseAttenuation_per_m(type, l); }, kColourBands[k]);
    w.attenuation_per_m = w.daylight_attenuation_per_m + turbidity;
    w.daylight_attenuation_per_m = w.attenuation_per_m;
    w.absorption_per_m = (w.attenuation_per_m - w.scattering_per_m).cwiseMax(0.0);
    w.source = std::string("Jerlov 1976 Table XXVII, type ") + ToString(type) +
               ", band-averaged K_d for every path (+ turbidity)";
  } else {
    w.absorption_per_m = c.absorption_per_m.value_or(BandAverages(&PopeFryWaterAbsorption_per_m));
    w.attenuation_per_m = w.absorption_per_m + w.scattering_per_m;
    w.daylight_attenuation_per_m = w.attenuation_per_m;
    w.source = c.water == "custom" ? "scene file"
                                   : "Pope & Fry 1997 absorption + Morel 1974 molecular "
                                     "scattering, band-averaged (+ turbidity)";
  }
  return w;
}

Housing ColourHousing(const Scene& scene) {
  const Housing& ir = scene.housing;
  OpticalConditions c;
  c.wavelength_m = scene.colour.wavelength_m;
  c.temperature_c = scene.medium.temperature_c;
  c.salinity_psu = scene.medium.salinity_psu;
  Housing h = NominalHousingAt(c, scene.medium.kind, ir.present ? ir.port_material : "custom");
  h.present = ir.present;
  h.air_gap_m = ir.air_gap_m;
  h.thickness_m = ir.thickness_m;
  h.tilt_rad = ir.tilt_rad;
  if (!h.present) h.RemoveLayers();
  // Indices the scene gave (relative to air) hold for colour too.
  if (ir.present && ir.port_material == "custom") h.port = ir.port;
  if (ir.outside_medium == "custom") {
    h.outside_medium = "custom";
    h.outside.n_phase = ir.outside.n_phase;
    h.outside.n_group = ir.outside.n_group;
  }
  h.outside.absorption_per_m = 0;  // the colour bands' attenuation is ColourWater's
  h.outside.scattering_per_m = 0;
  return HousingSeenFrom(h, scene.colour.ir_from_colour);
}

double SrgbEncode(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}
double SrgbDecode(double y) {
  y = std::clamp(y, 0.0, 1.0);
  return y <= 0.04045 ? y / 12.92 : std::pow((y + 0.055) / 1.055, 2.4);
}

struct ColourRenderer::Impl {
  ColourDescription desc;
  ColourWater water;
  Housing housing;
  std::unique_ptr<PortCamera> camera;
  bool noise = false;
  std::uint64_t seed = 1;
  double exposure = 1;
  Eigen::Vector3d to_sun = Eigen::Vector3d::Zero();  // world, unit
  double lamp_exponent = 1;
  embree::DeviceErrors errors;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<std::vector<Eigen::Vector3f>> colour;  // per geometry, per triangle

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
  // The light arriving at depth y (world) per band: sun (on a plane facing it) and sky.
  void LightAt(double y, Eigen::Vector3d* sun, Eigen::Vector3d* sky, double* sun_path_m) const {
    const double depth = std::max(0.0, y - desc.daylight.surface_y_m);
    *sun_path_m = depth / std::cos(desc.daylight.zenith_rad);
    const Eigen::Vector3d k = water.daylight_attenuation_per_m;
    *sun = desc.daylight.irradiance.cwiseProduct((-k * *sun_path_m).array().exp().matrix());
    *sky = desc.daylight.ambient_fraction *
           desc.daylight.irradiance.cwiseProduct((-k * depth).array().exp().matrix());
  }

  // value of the surface point x (world) with unit normal n facing the viewer and base colour
  // rho, seen over a water path of s metres by a camera at cam_w (world) with pose world_from_ir.
  Eigen::Vector3d Shade(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                        const Eigen::Vector3d& rho, double s, const Eigen::Vector3d& cam_w,
                        const Rigid3& world_from_ir) const {
    const Eigen::Vector3d c = water.attenuation_per_m;
    Eigen::Vector3d sun, sky;
    double sun_path = 0;
    LightAt(x.y(), &sun, &sky, &sun_path);
    Eigen::Vector3d e = sky;
    const double cos_sun = n.dot(to_sun);
    if (cos_sun > 0) {
      const double depth = std::max(0.0, x.y() - desc.daylight.surface_y_m);
      const double reach = depth > 0 ? sun_path : static_cast<double>(kMaxRayDistance_m);
      if (!Occluded(scene, x + kSurfaceOffset_m * n, to_sun,
                    static_cast<float>(std::min(reach, static_cast<double>(kMaxRayDistance_m)))))
        e += cos_sun * sun;
    }
    const Eigen::Vector3d lamp = world_from_ir * desc.lamp.offset_m;
    const Eigen::Vector3d to_lamp = lamp - x;
    const double r = to_lamp.norm();
    const Eigen::Vector3d l = to_lamp / r;
    const double cos_in = n.dot(l);
    const double cos_axis = -l.dot(world_from_ir.rotation * Eigen::Vector3d::UnitZ());
    if (cos_in > 0 && cos_axis > 0 && desc.lamp.intensity.maxCoeff() > 0 &&
        !Occluded(scene, x + kSurfaceOffset_m * n, l, static_cast<float>(r))) {
      const double profile = std::pow(cos_axis, lamp_exponent);
      e += desc.lamp.intensity.cwiseProduct((-c * r).array().exp().matrix()) * profile * cos_in /
           (r * r);
    }
    const Eigen::Vector3d transmitted = (-c * s).array().exp().matrix();
    return exposure * (rho.cwiseProduct(e).cwiseProduct(transmitted) + Veil(cam_w, s));
  }

  // The veiling light B(s) of a view path of s metres from a camera at cam_w.
  Eigen::Vector3d Veil(const Eigen::Vector3d& cam_w, double s) const {
    const Eigen::Vector3d c = water.attenuation_per_m, b = water.scattering_per_m;
    Eigen::Vector3d sun, sky;
    double unused = 0;
    LightAt(cam_w.y(), &sun, &sky, &unused);
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      if (!(b[k] > 0 && c[k] > 0)) continue;
      const double along = std::isfinite(s) ? -std::expm1(-c[k] * s) : 1.0;
      out[k] = b[k] * (sun[k] + sky[k]) * along / (4.0 * c[k]);
    }
    return out;
  }

  void Encode(const Eigen::Vector3d& value, const RandomStream* noise_stream,
              std::uint8_t* rgb) const {
    for (int k = 0; k < 3; ++k) {
      double v = value[k];
      if (noise_stream) {
        const double electrons = std::max(0.0, v) * desc.full_well_e;
        v += std::sqrt(electrons + desc.read_noise_e * desc.read_noise_e) / desc.full_well_e *
             noise_stream->Normal(static_cast<std::uint64_t>(k));
      }
      rgb[k] = static_cast<std::uint8_t>(std::lround(255.0 * SrgbEncode(v)));
    }
  }

  Eigen::Vector3d ShadeHit(const Hit& hit, const Eigen::Vector3d& x, const Eigen::Vector3d& dir,
                           double s, const Eigen::Vector3d& cam_w,
                           const Rigid3& world_from_ir) const {
    Eigen::Vector3d n = hit.normal;
    if (n.dot(dir) > 0) n = -n;
    const Eigen::Vector3d rho = colour[hit.geom][hit.prim].cast<double>();
    return Shade(x, n, rho, s, cam_w, world_from_ir);
  }
};

ColourRenderer::ColourRenderer(const Scene& scene, const std::vector<TriangleMesh>& meshes,
                               bool ideal)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.desc = scene.colour;
  m.water = ResolveColourWater(scene);
  m.housing = ColourHousing(scene);
  m.camera = std::make_unique<PortCamera>(m.desc.intrinsics, FlatPort(m.housing));
  m.noise = !ideal && m.desc.noise;
  m.seed = scene.render.seed;
  m.exposure = std::exp2(m.desc.exposure_ev);
  const double zen = m.desc.daylight.zenith_rad, az = m.desc.daylight.azimuth_rad;
  // World +y is down: the sun is up (-y), behind the camera (-z) at azimuth 0.
  m.to_sun =
      Eigen::Vector3d(std::sin(zen) * std::sin(az), -std::cos(zen), -std::sin(zen) * std::cos(az));
  m.lamp_exponent = std::log(0.5) / std::log(std::cos(m.desc.lamp.half_power_rad));

  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw RuntimeError("cannot create the Embree device");
  rtcSetDeviceErrorFunction(m.device, embree::ErrorCallback, &m.errors);
  m.scene = embree::BuildTriangleScene(m.device, m.errors, meshes,
                                       [&](unsigned id, const TriangleMesh& mesh) {
                                         if (m.colour.size() <= id) m.colour.resize(id + 1);
                                         std::vector<Eigen::Vector3f>& colours = m.colour[id];
                                         for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
                                           colours.push_back(mesh.BaseColour(t));
                                       });
}

ColourRenderer::~ColourRenderer() = default;

const PortCamera& ColourRenderer::camera() const {
  return *impl_->camera;
}
const ColourWater& ColourRenderer::water() const {
  return impl_->water;
}
const Housing& ColourRenderer::housing() const {
  return impl_->housing;
}

ColourRenderer::PointColour ColourRenderer::ColourOfIrPoint(const Rigid3& world_from_ir,
                                                            const Eigen::Vector3d& p_in_ir) const {
  const Impl& m = *impl_;
  PointColour out;
  const Rigid3 world_from_colour = world_from_ir * m.desc.ir_from_colour;
  const Eigen::Vector3d p_c = m.desc.ir_from_colour.Inverse() * p_in_ir;
  const PortCamera::Projection proj = m.camera->Project(p_c);
  if (proj.status != RayStatus::kOk) return out;
  // The colour camera's own ray at that (continuous) pixel position, through its port: what the
  // colour image holds there. It reaches the point unless something lies in front of it.
  const FlatPort::Trace tr = m.camera->Ray(proj.pixel.x(), proj.pixel.y());
  if (tr.status != RayStatus::kOk) return out;
  const Eigen::Vector3d org = world_from_colour * tr.exit_point;
  const Eigen::Vector3d dir = world_from_colour.rotation * tr.direction_out;
  const Hit hit = Intersect(m.scene, org, dir, 0.0f, kMaxRayDistance_m);
  if (!hit.hit ||
      std::abs(static_cast<double>(hit.t) - proj.outside_length_m) > kVisibilityTolerance_m)
    return out;
  out.seen = true;
  out.colour_pixel = proj.pixel;
  const double s = static_cast<double>(hit.t);
  out.value = m.ShadeHit(hit, org + s * dir, dir, s, world_from_colour.translation, world_from_ir);
  return out;
}

RgbImage ColourRenderer::RenderRegistered(int frame_index, const Rigid3& world_from_ir,
                                          const RenderedFrame& ir) const {
  const Impl& m = *impl_;
  RgbImage img;
  img.width = ir.width;
  img.height = ir.height;
  img.pixels.assign(3 * static_cast<std::size_t>(ir.width) * ir.height, 0);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, ir.height), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
          for (int u = 0; u < ir.width; ++u) {
            const std::size_t i = ir.index(u, v);
            if (!(ir.true_z[i] > 0)) continue;
            const PointColour pc = ColourOfIrPoint(
                world_from_ir, Eigen::Vector3d(ir.true_x[i], ir.true_y[i], ir.true_z[i]));
            if (!pc.seen) continue;
            const RandomStream noise = render_streams::RegisteredColourNoise(
                m.seed, frame_index, render_streams::PixelKey(u, v));
            m.Encode(pc.value, m.noise ? &noise : nullptr, Pixel(&img, u, v));
          }
      });
  return img;
}

RgbImage ColourRenderer::RenderFull(int frame_index, const Rigid3& world_from_ir) const {
  const Impl& m = *impl_;
  const Intrinsics& k = m.desc.intrinsics;
  RgbImage img;
  img.width = k.width_px;
  img.height = k.height_px;
  img.pixels.assign(3 * static_cast<std::size_t>(img.width) * img.height, 0);
  const Rigid3 world_from_colour = world_from_ir * m.desc.ir_from_colour;
  const Eigen::Matrix3d r = world_from_colour.rotation.toRotationMatrix();
  tbb::parallel_for(
      tbb::blocked_range<int>(0, img.height), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
          for (int u = 0; u < img.width; ++u) {
            const FlatPort::Trace tr = m.camera->Ray(u, v);
            if (tr.status != RayStatus::kOk) continue;
            const Eigen::Vector3d org = world_from_colour * tr.exit_point;
            const Eigen::Vector3d dir = r * tr.direction_out;
            const Hit hit = Intersect(m.scene, org, dir, 0.0f, kMaxRayDistance_m);
            Eigen::Vector3d value;
            if (hit.hit) {
              const Eigen::Vector3d x = org + static_cast<double>(hit.t) * dir;
              value = m.ShadeHit(hit, x, dir, static_cast<double>(hit.t),
                                 world_from_colour.translation, world_from_ir);
            } else {
              value = m.exposure * m.Veil(world_from_colour.translation,
                                          std::numeric_limits<double>::infinity());
            }
            const RandomStream noise =
                render_streams::ColourNoise(m.seed, frame_index, render_streams::PixelKey(u, v));
            m.Encode(value, m.noise ? &noise : nullptr, Pixel(&img, u, v));
          }
      });
  return img;
}

}  // namespace aquatof
