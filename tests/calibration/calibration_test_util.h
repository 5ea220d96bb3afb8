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

#include "../common/housing_util.h"
#include "aquatof/calibration/detection.h"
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

// The simulator's default housing (3 mm PMMA in fresh water at 20 C, 850 nm: media.h's
// air-relative indices, dataset.json's values) with a tilted port.
inline Housing TrueHousing(double tilt_x_deg = 1.5, double tilt_y_deg = -0.8,
                           double air_gap_m = 0.002) {
  return WaterHousing(air_gap_m, 0.003, Eigen::Vector2d(tilt_x_deg, tilt_y_deg) * kDegToRad);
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
  double port_thickness_m = 0.003;
  double temperature_c = 20;      // of the medium
  bool unlimited_window = false;  // else the default housing window (scenes/README.md)
  int samples_per_pixel = 4;      // the renderer's default
  bool noise = true;              // the renderer's default
  std::uint64_t seed = 1;
};

inline BoardRenderer MakeBoardRenderer(const BoardSceneOptions& o,
                                       const RenderSettings& settings = {}) {
  std::ostringstream yaml;
  yaml << "format: aquatof-scene/1\n";
  if (o.housing)
    yaml << "housing: {air_gap_m: " << o.air_gap_m
         << ", port: {material: pmma, thickness_m: " << o.port_thickness_m << "}, tilt_deg: ["
         << o.tilt_x_deg << ", " << o.tilt_y_deg << "]"
         << (o.unlimited_window ? ", window_m: [0, 0]" : "") << "}\n";
  yaml << "medium: {kind: " << (o.water ? "water" : "air") << ", temperature_c: " << o.temperature_c
       << "}\n"
       << "objects:\n  - asset: builtin:checkerboard\n    pose: {translation_m: [0, 0, 0]}\n"
       << "render: {samples_per_pixel: " << o.samples_per_pixel
       << ", noise: " << (o.noise ? "true" : "false") << ", seed: " << o.seed << "}\n";
  BoardRenderer out;
  out.scene = ParseScene(yaml.str(), "board-scene.yaml", ".", {});
  out.renderer = std::make_unique<Renderer>(out.scene, LoadSceneMeshes(out.scene), settings);
  return out;
}

// The IR amplitude and depth as the dataset writer stores them (ir/NNNNNN.png: DN rounded to
// uint16; depth/NNNNNN.png: reported Z in mm).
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

inline ImageU16 DepthImage(const RenderedFrame& f) {
  ImageU16 img;
  img.width = f.width;
  img.height = f.height;
  img.pixels.resize(f.depth_m.size());
  for (std::size_t i = 0; i < f.depth_m.size(); ++i)
    img.pixels[i] = static_cast<std::uint16_t>(
        std::clamp(std::round(1000.0 * static_cast<double>(f.depth_m[i])), 0.0, 65535.0));
  return img;
}

// Board views that a careful operator takes: the board centre aimed along a golden-angle spiral
// of directions out to `reach` (1 = the image edges), at three distances from `near_m` to
// `far_m`, tilted up to `max_tilt_deg` about both axes and turned in its plane, each pulled
// toward the image centre until the whole board (margin included) is in the image of `camera`
// with every inner corner 8 px inside.
inline std::vector<Rigid3> BoardPoses(const RefractiveCamera& camera, int count, double near_m,
                                      double far_m, double max_tilt_deg = 30.0,
                                      double reach = 1.0) {
  std::vector<Rigid3> poses;
  const double w = camera.width() - 1.0, h = camera.height() - 1.0;
  auto inside = [&](const Rigid3& p) {
    for (const Eigen::Vector3d& c : BoardSpec{}.InnerCorners()) {
      const RefractiveCamera::Projection pr = camera.Project(p * c);
      if (pr.status != RayStatus::kOk || pr.pixel.x() < 8 || pr.pixel.y() < 8 ||
          pr.pixel.x() > w - 8 || pr.pixel.y() > h - 8)
        return false;
    }
    for (double x : {-0.135, 0.135})
      for (double y : {-0.15, 0.15}) {
        const RefractiveCamera::Projection pr = camera.Project(p * Eigen::Vector3d(x, y, 0));
        if (pr.status != RayStatus::kOk || pr.pixel.x() < 0 || pr.pixel.y() < 0 ||
            pr.pixel.x() > w || pr.pixel.y() > h)
          return false;
      }
    return true;
  };
  for (int i = 0; i < count; ++i) {
    const double a = i * 2.399963229728653, r = reach * std::sqrt((i + 0.5) / count);
    const double d = near_m + (far_m - near_m) * ((i % 3) / 2.0);
    Rigid3 p;
    p.rotation = Eigen::Quaterniond(RotationFromXyzFixed(
        Eigen::Vector3d(max_tilt_deg * kDegToRad * std::sin(2.0 * a),
                        max_tilt_deg * kDegToRad * std::cos(3.0 * a), 0.3 * std::sin(a))));
    for (double shrink = 1.0; shrink > 0; shrink -= 0.05) {
      p.translation = Eigen::Vector3d(shrink * r * 0.45 * d * std::cos(a),
                                      shrink * r * 0.38 * d * std::sin(a), d);
      if (inside(p)) break;
    }
    poses.push_back(p);
  }
  return poses;
}

// Under water: 0.42-0.58 m, inside the Kinect's valid 0.39-0.65 m.
inline std::vector<Rigid3> UnderwaterBoardPoses(int count) {
  static const RefractiveCamera camera(Intrinsics::KinectV2(), FlatPort(TrueHousing()));
  return BoardPoses(camera, count, 0.42, 0.58);
}

}  // namespace aquatof::testing
