#pragma once
// The Kinect v2 colour camera (Embree): what it sees through the same flat port as the IR camera
// under water, in three bands (R, G, B of media.h's kColourBands), docs/physics.md section 9. The
// radiance of a Lambertian surface point x seen over a water path s is, per band k,
//   value_k = 2^ev [ rho_k (E_sun_k + E_sky_k + E_lamp_k) exp(-c_k s) + B_k(s) ],
//   E_sun  = E0 exp(-K_k d_sun) max(0, n.l) (unshadowed),  d_sun the sun's path from the surface,
//   E_sky  = f E0 exp(-K_k depth(x)),
//   E_lamp = I (cos theta)^m / r^2 exp(-c_k r) max(0, n.l_lamp) (unshadowed),
//   B_k(s) = b_k E_cam_k (1 - exp(-c_k s)) / (4 c_k)  (isotropic single scattering of the light
//            at the camera's depth along the view path: the veiling light),
// in units where a white Lambertian surface under unit irradiance gives 1; then noise, clipping
// to [0, 1], the sRGB transfer function and 8 bits.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "aquatof/core/colour_camera.h"
#include "aquatof/core/mesh.h"
#include "aquatof/core/rigid.h"
#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/snapshot.h"

namespace aquatof {

// The water (or air) in the colour bands, per band R, G, B, m^-1.
struct ColourWater {
  Eigen::Vector3d absorption_per_m = Eigen::Vector3d::Zero();   // a
  Eigen::Vector3d scattering_per_m = Eigen::Vector3d::Zero();   // b
  Eigen::Vector3d attenuation_per_m = Eigen::Vector3d::Zero();  // c = a + b: view and lamp paths
  Eigen::Vector3d daylight_attenuation_per_m = Eigen::Vector3d::Zero();  // K: the sun's path
  std::string source;  // where the numbers come from (dataset.json)
};
// pure: Pope & Fry absorption and molecular scattering (media.h) averaged over each band, plus the
// scene's turbidity (medium.scattering_per_m, scaled as lambda^-1 from the sensor's wavelength),
// K = c. jerlov_T: K from Jerlov's table averaged over each band, used for every path (c = K),
// b as for pure water. custom: the scene's absorption_per_m and scattering_per_m, K = c. Air:
// all zero.
ColourWater ResolveColourWater(const Scene& scene);

// The colour camera's housing: the scene's port seen from the colour camera (HousingSeenFrom) with
// the indices at colour.wavelength_nm.
Housing ColourHousing(const Scene& scene);

// sRGB transfer function of a linear value in [0, 1] (IEC 61966-2-1).
double SrgbEncode(double linear);
double SrgbDecode(double encoded);

class ColourRenderer {
 public:
  // `meshes` as the Renderer takes them (world frame, one per object). `ideal`: no noise.
  ColourRenderer(const Scene& scene, const std::vector<TriangleMesh>& meshes, bool ideal);
  ~ColourRenderer();
  ColourRenderer(const ColourRenderer&) = delete;
  ColourRenderer& operator=(const ColourRenderer&) = delete;

  // Colour registered to the IR camera: each IR pixel shows what the colour camera records where
  // the point its pixel-centre ray hits (`ir.true_x/y/z`, the renderer's truth) projects through
  // the colour camera's port (PortCamera::Project; the colour camera's ray at that continuous
  // pixel position is traced and shaded), at the IR camera's size; black where the colour camera
  // does not see that point (occluded, outside its image, blocked by the housing) or the IR ray
  // hits nothing.
  RgbImage RenderRegistered(int frame_index, const Rigid3& world_from_ir,
                            const RenderedFrame& ir) const;
  // The colour camera's own image (pixel-centre rays), colour.intrinsics' size.
  RgbImage RenderFull(int frame_index, const Rigid3& world_from_ir) const;

  // The linear value (before exposure, noise and encoding) the colour camera records of an
  // IR-camera-frame point, and where: false if it does not see the point.
  struct PointColour {
    bool seen = false;
    Eigen::Vector3d value = Eigen::Vector3d::Zero();
    Eigen::Vector2d colour_pixel = Eigen::Vector2d::Zero();
  };
  PointColour ColourOfIrPoint(const Rigid3& world_from_ir, const Eigen::Vector3d& p_in_ir) const;

  const PortCamera& camera() const;
  const ColourWater& water() const;
  const Housing& housing() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aquatof
