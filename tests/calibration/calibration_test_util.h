#pragma once
// Shared truth for the calibration tests: the housing of the simulator's defaults with a tilted
// port, and the exact camera model built from it through core/.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/core/calibration_file.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/port.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rigid.h"
#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"

namespace aquatof::testing {

// Air-relative indices of the simulator at 850 nm, 20 C (dataset.json's values).
inline CalibrationHousing TrueHousing(double tilt_x_deg = 1.5, double tilt_y_deg = -0.8,
                                      double air_gap_m = 0.002) {
  CalibrationHousing h;
  h.air_gap_m = air_gap_m;
  h.thickness_m = 0.003;
  h.normal_in_camera = PortNormalFromTilt(tilt_x_deg * kDegToRad, tilt_y_deg * kDegToRad);
  return h;
}

inline FlatPort::Options PortOptions(const CalibrationHousing& h) {
  FlatPort::Options o;
  o.air_gap_m = h.air_gap_m;
  o.thickness_m = h.thickness_m;
  o.tilt_rad = TiltFromNormal(h.normal_in_camera);
  o.port.n_phase = h.n_port;
  o.port.n_group = h.n_port_group;
  o.outside.n_phase = h.n_water;
  o.outside.n_group = h.n_water_group;
  return o;
}

// Angle between two unit normals, degrees.
inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegToRad;
}

// Board poses at two working distances under water (within the Kinect's valid 0.39-0.65 m),
// tilted up to `max_tilt_deg`, spread over the field of view.
inline std::vector<Rigid3> TwoDistancePoses(int count, double near_m = 0.42, double far_m = 0.56,
                                            double max_tilt_deg = 25.0) {
  std::vector<Rigid3> near = CalibrationBoardPoses(near_m, max_tilt_deg, count - count / 2);
  const std::vector<Rigid3> far = CalibrationBoardPoses(far_m, max_tilt_deg, count / 2);
  near.insert(near.end(), far.begin(), far.end());
  return near;
}

// builtin:checkerboard at the world origin, seen through the housing (tilt in degrees; none =
// bare sensor) in water or air. A board view is rendered at world_from_camera =
// camera_from_board.Inverse(); the exact camera of the rendering is renderer->camera().
struct BoardRenderer {
  Scene scene;
  std::unique_ptr<Renderer> renderer;
  const RefractiveCamera& camera() const { return renderer->camera(); }
  RenderedFrame Render(int frame, const Rigid3& camera_from_board) const {
    return renderer->Render(frame, camera_from_board.Inverse());
  }
};

struct BoardSceneOptions {
  bool water = true;
  bool housing = true;
  double air_gap_m = 0.002;
  double tilt_x_deg = 1.5, tilt_y_deg = -0.8;
  int samples_per_pixel = 4;  // the renderer's default
  bool noise = true;          // the renderer's default
  std::uint64_t seed = 1;
};

inline BoardRenderer MakeBoardRenderer(const BoardSceneOptions& o,
                                       const RenderSettings& settings = {}) {
  std::ostringstream yaml;
  yaml << "format: aquatof-scene/1\n";
  if (o.housing)
    yaml << "housing: {air_gap_m: " << o.air_gap_m
         << ", port: {material: pmma, thickness_m: 0.003}, tilt_deg: [" << o.tilt_x_deg << ", "
         << o.tilt_y_deg << "]}\n";
  yaml << "medium: {kind: " << (o.water ? "water" : "air") << "}\n"
       << "objects:\n  - asset: builtin:checkerboard\n    pose: {translation_m: [0, 0, 0]}\n"
       << "render: {samples_per_pixel: " << o.samples_per_pixel
       << ", noise: " << (o.noise ? "true" : "false") << ", seed: " << o.seed << "}\n";
  BoardRenderer out;
  out.scene = ParseScene(yaml.str(), "board-scene.yaml", ".", {});
  out.renderer = std::make_unique<Renderer>(out.scene, LoadSceneMeshes(out.scene), settings);
  return out;
}

// The IR amplitude as the dataset writer stores it (ir/NNNNNN.png: DN rounded to uint16).
inline ImageU16 AmplitudeImage(const RenderedFrame& f) {
  ImageU16 img;
  img.width = f.width;
  img.height = f.height;
  img.pixels.resize(f.amplitude_dn.size());
  for (std::size_t i = 0; i < f.amplitude_dn.size(); ++i)
    img.pixels[i] = static_cast<std::uint16_t>(
        std::clamp(std::round(static_cast<double>(f.amplitude_dn[i])), 0.0, 65535.0));
  return img;
}

// Board views that a careful operator takes under water: the whole board in the image, at 0.42
// to 0.58 m (inside the Kinect's valid 0.39-0.65 m), tilted up to 30 degrees about both axes,
// moved about the field of view.
inline std::vector<Rigid3> UnderwaterBoardPoses(int count) {
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    const double a = i * 2.399963229728653, r = std::sqrt((i + 0.5) / count);
    const double d = 0.42 + 0.16 * ((i % 3) / 2.0);
    Rigid3 p;
    p.rotation = Eigen::Quaterniond(RotationFromXyzFixed(
        Eigen::Vector3d(30.0 * kDegToRad * std::sin(2.0 * a), 30.0 * kDegToRad * std::cos(3.0 * a),
                        0.15 * std::sin(a))));
    p.translation =
        Eigen::Vector3d(0.09 * d * r * std::cos(a) / 0.5, 0.06 * d * r * std::sin(a) / 0.5, d);
    poses.push_back(p);
  }
  return poses;
}

}  // namespace aquatof::testing
