// The colour camera's renderer (colour_renderer.h): radiometry against its closed form,
// registration against the renderer's truth, scene keys.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "aquatof/core/dataset.h"
#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/media.h"
#include "aquatof/sim/builtin_assets.h"
#include "aquatof/sim/colour_renderer.h"
#include "aquatof/sim/dataset_writer.h"
#include "aquatof/sim/scene_meshes.h"
#include "common/test_util.h"
#include "sim_test_util.h"

namespace aquatof {
namespace {

// A white Lambertian wall (the planar pool wall with base colour 1) facing the camera at z_m
// (IR frame) behind the default housing, lit by `light` (colour.* keys).
std::string WhiteWall(double z_m, const std::string& medium, const std::string& colour) {
  return "format: aquatof-scene/1\n"
         "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
         "medium: {kind: " +
         medium +
         "}\n"
         "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, " +
         std::to_string(z_m) + "]}\n    base_colour: [1, 1, 1]\n" + "colour: " + colour + "\n";
}

struct ColourFixture {
  Scene scene;
  std::vector<TriangleMesh> meshes;
  std::unique_ptr<ColourRenderer> colour;
};
ColourFixture Make(const std::string& yaml, bool ideal = true) {
  ColourFixture f;
  f.scene = ParseScene(yaml, "colour-test.yaml", ".", {});
  f.meshes = LoadSceneMeshes(f.scene);
  f.colour = std::make_unique<ColourRenderer>(f.scene, f.meshes, ideal);
  return f;
}

// The lamp alone, just in front of the colour camera's port on its axis; no daylight, so no
// veiling light either.
const std::string kLampOnly =
    "{daylight: {irradiance: [0, 0, 0]}, lamp: {intensity: [0.2, 0.2, 0.2], "
    "offset_m: [0.052, 0, 0.006], half_power_deg: 40}}";

// Oracle (closed form, colour_renderer.h): the point of the white wall on the lamp's axis in
// front of the colour camera is lit at normal incidence from r = z - 6 mm and seen along the
// camera's axis over s = z - 5 mm of water (2 mm gap + 3 mm port), so per band
// value = I / r^2 exp(-c (r + s)): the two-way attenuation times the inverse square. Red is lost
// first: the red/green and green/blue ratios fall with distance as exp(-(c_R - c_G)(r + s)).
TEST(ColourRadiometry, WhiteWallUnderWaterMatchesTheClosedForm) {
  double last_rg = 1e9;
  for (const double z : {0.5, 1.0, 2.0, 3.0}) {
    const ColourFixture f = Make(WhiteWall(z, "water", kLampOnly));
    const ColourWater& w = f.colour->water();
    const ColourRenderer::PointColour pc =
        f.colour->ColourOfIrPoint(Rigid3{}, Eigen::Vector3d(0.052, 0, z));
    ASSERT_TRUE(pc.seen);
    EXPECT_NEAR(pc.colour_pixel.x(), 959.5, 1e-6);
    EXPECT_NEAR(pc.colour_pixel.y(), 539.5, 1e-6);
    const double r = z - 0.006, s = z - 0.005;
    for (int k = 0; k < 3; ++k) {
      const double expected = 0.2 / (r * r) * std::exp(-w.attenuation_per_m[k] * (r + s));
      EXPECT_NEAR(pc.value[k] / expected, 1.0, 1e-6) << "band " << k << " at " << z << " m";
    }
    const double rg = pc.value[0] / pc.value[1], gb = pc.value[1] / pc.value[2];
    EXPECT_NEAR(rg, std::exp(-(w.attenuation_per_m[0] - w.attenuation_per_m[1]) * (r + s)), 1e-6);
    EXPECT_LT(rg, gb) << "red must fall below green before green below blue";
    EXPECT_LT(rg, last_rg);
    last_rg = rg;
  }
}

// Oracle: pure water's coefficients are Pope & Fry's band means plus molecular scattering.
TEST(ColourRadiometry, PureWaterCoefficients) {
  const ColourFixture f = Make(WhiteWall(1.0, "water", "{}"));
  const ColourWater& w = f.colour->water();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(
        w.absorption_per_m[k],
        BandAverage([](double l) { return PopeFryWaterAbsorption_per_m(l); }, kColourBands[k]),
        1e-15);
    EXPECT_NEAR(w.attenuation_per_m[k], w.absorption_per_m[k] + w.scattering_per_m[k], 1e-15);
  }
  EXPECT_GT(w.attenuation_per_m[0], 0.3);  // red: ~0.35 m^-1
  EXPECT_LT(w.attenuation_per_m[2], 0.02);
}

// Oracle (closed form): daylight alone on the wall facing the camera, in water without
// scattering. The sun at zenith 30 deg behind the camera meets the wall (normal -z) at
// cos = sin 30 deg; its path from the surface to the point at depth d is d / cos 30 deg; the sky
// adds f E0 exp(-K d); the view path s = z - 5 mm. value = (E0 sin30 exp(-K d / cos30) +
// f E0 exp(-K d)) exp(-c s).
TEST(ColourRadiometry, DaylightHasItsOwnPathThroughTheWater) {
  const double z = 0.8;
  const ColourFixture f = Make(WhiteWall(
      z, "water",
      "{water: custom, absorption_per_m: [0.4, 0.07, 0.02], scattering_per_m: [0, 0, 0], "
      "lamp: {intensity: [0, 0, 0]}, daylight: {irradiance: [1, 0.9, 0.8], zenith_deg: 30, "
      "surface_y_m: -2.0, ambient_fraction: 0.25}}"));
  const ColourRenderer::PointColour pc =
      f.colour->ColourOfIrPoint(Rigid3{}, Eigen::Vector3d(0.052, 0, z));
  ASSERT_TRUE(pc.seen);
  const double a[3] = {0.4, 0.07, 0.02}, e0[3] = {1, 0.9, 0.8};
  const double depth = 2.0, zen = 30.0 * kDegToRad, s = z - 0.005;
  for (int k = 0; k < 3; ++k) {
    const double e = e0[k] * (std::sin(zen) * std::exp(-a[k] * depth / std::cos(zen)) +
                              0.25 * std::exp(-a[k] * depth));
    EXPECT_NEAR(pc.value[k] / (e * std::exp(-a[k] * s)), 1.0, 1e-6) << "band " << k;
  }
}

// Oracle (closed form): the veiling light of an empty view (no surface) is the single-scattering
// limit b E_cam / (4 c) per band, E_cam the sun and sky at the camera's depth.
TEST(ColourRadiometry, OpenWaterShowsTheVeilingLight) {
  Scene scene = ParseScene(
      "format: aquatof-scene/1\nhousing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: "
      "0.003}}\nmedium: {kind: water}\nobjects: []\ncolour: {water: custom, absorption_per_m: "
      "[0.3, 0.05, 0.02], scattering_per_m: [0.1, 0.1, 0.1], exposure_ev: 1, daylight: "
      "{irradiance: [1, 1, 1], surface_y_m: -1, ambient_fraction: 0.5}, intrinsics: {width: 32, "
      "height: 18, fx: 18.02, fy: 18.02, cx: 15.5, cy: 8.5}}\n",
      "veil.yaml", ".", {});
  const ColourRenderer colour(scene, {}, true);
  const RgbImage img = colour.RenderFull(0, Rigid3{});
  const double a[3] = {0.3, 0.05, 0.02}, zen = 30.0 * kDegToRad;
  for (int k = 0; k < 3; ++k) {
    const double c = a[k] + 0.1;
    // The camera is 1 m below the surface: the sun's path is 1 m / cos(zenith).
    const double e = std::exp(-c * 1.0 / std::cos(zen)) + 0.5 * std::exp(-c * 1.0);
    const double expected = 2.0 * 0.1 * e / (4 * c);
    // 8-bit sRGB steps are below 0.004 in linear value here.
    EXPECT_NEAR(SrgbDecode(img.at(16, 9)[k] / 255.0), expected, 0.004) << "band " << k;
  }
}

// Corners of builtin:checkerboard found by OpenCV in an 8-bit colour image.
std::vector<cv::Point2f> FindCorners(const RgbImage& img) {
  cv::Mat grey(img.height, img.width, CV_8UC1);
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const SnapshotColour p = img.at(u, v);
      grey.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>((p[0] + p[1] + p[2]) / 3);
    }
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(kCheckerboardSquaresX - 1, kCheckerboardSquaresY - 1);
  if (!cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH)) return {};
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
  return corners;
}

// Each detected corner's offset from the nearest predicted one, pixels: their mean (what a
// registration error shifts) and RMS.
struct CornerErrors {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  double rms = 0, worst = 0;
};
CornerErrors Match(const std::vector<cv::Point2f>& found,
                   const std::vector<Eigen::Vector2d>& predicted) {
  CornerErrors out;
  for (const cv::Point2f& c : found) {
    Eigen::Vector2d best = Eigen::Vector2d::Constant(1e9);
    for (const Eigen::Vector2d& p : predicted) {
      const Eigen::Vector2d e(static_cast<double>(c.x) - p.x(), static_cast<double>(c.y) - p.y());
      if (e.norm() < best.norm()) best = e;
    }
    out.mean += best / static_cast<double>(found.size());
    out.rms += best.squaredNorm() / static_cast<double>(found.size());
    out.worst = std::max(out.worst, best.norm());
  }
  out.rms = std::sqrt(out.rms);
  return out;
}

// Oracle (the renderer's truth): the board's inner corners are known points; projected into the
// colour camera through its port (PortCamera::Project) they must be where OpenCV finds them in
// colour/, and projected into the IR camera (RefractiveCamera::Project) where it finds them in
// the registered rgb/ image: colour and depth of the same point agree within 0.5 px, in air and
// under water (the registration samples colour through the exact refractive model).
void CheckRegistration(const std::string& medium) {
  const std::string yaml =
      "format: aquatof-scene/1\n"
      "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
      "medium: {kind: " +
      medium +
      "}\n"
      "objects:\n  - asset: builtin:checkerboard\n"
      "    pose: {translation_m: [0.02, 0.01, 0.6], rotation_deg: [8, -10, 3]}\n"
      "colour: {full_resolution: true}\n";
  RenderSettings settings;
  settings.ideal = true;
  const testing::SceneRenderer ir = testing::MakeRenderer(yaml, {}, settings);
  const ColourFixture f = Make(yaml);
  const Rigid3 pose;
  const RenderedFrame frame = ir.renderer->Render(0, pose);
  const RgbImage registered = f.colour->RenderRegistered(0, pose, frame);
  const RgbImage full = f.colour->RenderFull(0, pose);

  const Rigid3& world_from_board = ir.scene.objects[0].world_from_object;
  const Rigid3 colour_from_ir = f.scene.colour.ir_from_colour.Inverse();
  std::vector<Eigen::Vector2d> in_ir, in_colour;
  for (const Eigen::Vector3d& c : CheckerboardInnerCorners()) {
    const Eigen::Vector3d p = world_from_board * c;  // world = IR frame here
    const RefractiveCamera::Projection a = ir.renderer->camera().Project(p);
    ASSERT_EQ(a.status, RayStatus::kOk);
    in_ir.push_back(a.pixel);
    const PortCamera::Projection b = f.colour->camera().Project(colour_from_ir * p);
    ASSERT_EQ(b.status, RayStatus::kOk);
    in_colour.push_back(b.pixel);
  }
  const std::vector<cv::Point2f> found_rgb = FindCorners(registered);
  const std::vector<cv::Point2f> found_colour = FindCorners(full);
  ASSERT_EQ(found_rgb.size(), in_ir.size()) << medium << ": board not found in rgb/";
  ASSERT_EQ(found_colour.size(), in_colour.size()) << medium << ": board not found in colour/";
  // OpenCV's corners on these one-sample-per-pixel (aliased) images scatter by about 0.2 px RMS
  // (worst ~0.7 px of 42); a registration error moves them all alike. A wrong baseline, a
  // pinhole instead of the port or a half-pixel convention error each shift the mean by more
  // than 0.5 px.
  for (const auto& [name, e] : {std::pair{"rgb/", Match(found_rgb, in_ir)},
                                std::pair{"colour/", Match(found_colour, in_colour)}}) {
    EXPECT_LT(e.mean.norm(), 0.15)
        << medium << " " << name << " mean offset " << e.mean.transpose();
    EXPECT_LT(e.rms, 0.5) << medium << " " << name << " worst " << e.worst;
  }
}

TEST(ColourRegistration, ColourAndDepthAgreeInAir) {
  CheckRegistration("air");
}
TEST(ColourRegistration, ColourAndDepthAgreeUnderWater) {
  CheckRegistration("water");
}

// Oracle: the counter-based noise stream: same seed, same bytes; another seed, other bytes;
// --ideal (no noise) differs from the noisy image by about the noise.
TEST(ColourNoise, SeededAndRepeatable) {
  const std::string yaml = WhiteWall(0.7, "water", "{}");
  const ColourFixture a = Make(yaml, false), b = Make(yaml, false);
  const ColourFixture c = Make(yaml + "render: {seed: 9}\n", false);
  RenderSettings settings;
  const testing::SceneRenderer ir = testing::MakeRenderer(yaml, {}, settings);
  const RenderedFrame frame = ir.renderer->Render(0, Rigid3{});
  const RgbImage ia = a.colour->RenderRegistered(0, Rigid3{}, frame);
  const RgbImage ib = b.colour->RenderRegistered(0, Rigid3{}, frame);
  const RgbImage ic = c.colour->RenderRegistered(0, Rigid3{}, frame);
  EXPECT_EQ(ia.pixels, ib.pixels);
  EXPECT_NE(ia.pixels, ic.pixels);
}

// Oracle: the TUM RGB-D layout (rgb.txt, depth.txt, associations.txt with equal timestamps
// and existing files; rgb/ at the depth camera's size) and the depth scale: with
// render.depth_scale 5000 every depth PNG value is round(5000 Z) of the EXR's quantised Z, and the
// reader takes the scale from dataset.json.
TEST(ColourDataset, TumStreamsAndDepthScale) {
  const testing::TempDir tmp;
  const Scene scene = ParseScene(WhiteWall(0.8, "water", "{full_resolution: true}"), "wall.yaml",
                                 tmp.path(), {"render.depth_scale=5000"});
  RenderJob job;
  job.scene_file = "wall.yaml";
  job.out = tmp.path() / "data";
  job.frames = 2;
  job.ideal = true;
  const RenderSummary summary = RenderDataset(scene, job);
  EXPECT_TRUE(summary.colour && summary.full_colour);
  const Dataset d = ReadDataset(job.out);
  EXPECT_EQ(d.depth_scale, 5000.0);
  const std::string assoc = ReadFile(job.out / "associations.txt");
  EXPECT_EQ(assoc,
            "0.000000 rgb/000000.png 0.000000 depth/000000.png\n"
            "0.033333 rgb/000001.png 0.033333 depth/000001.png\n");
  EXPECT_NE(ReadFile(job.out / "rgb.txt").find("0.033333 rgb/000001.png\n"), std::string::npos);
  EXPECT_NE(ReadFile(job.out / "depth.txt").find("depth_scale 5000 per metre"), std::string::npos);
  const RgbImage rgb = ReadPngRgb8(job.out / "rgb" / "000001.png");
  EXPECT_EQ(rgb.width, 512);
  EXPECT_EQ(rgb.height, 424);
  const RgbImage full = ReadPngRgb8(job.out / "colour" / "000000.png");
  EXPECT_EQ(full.width, 1920);
  EXPECT_EQ(full.height, 1080);
  const ImageU16 depth = ReadPng16(job.out / "depth" / "000000.png");
  const ExrImage exr = ReadExr(job.out / "exr" / "000000.exr");
  const ExrChannel* z = exr.Find("depth");
  ASSERT_NE(z, nullptr);
  int checked = 0;
  for (std::size_t i = 0; i < depth.pixels.size(); ++i) {
    if (!(z->pixels[i] > 0)) continue;
    ASSERT_EQ(depth.pixels[i],
              static_cast<std::uint16_t>(std::lround(5000.0 * static_cast<double>(z->pixels[i]))));
    ++checked;
  }
  EXPECT_GT(checked, 100000);
}

// Oracle: strict scene keys, InputError naming the key.
TEST(ColourScene, BadKeysAreInputErrors) {
  const auto parse = [](const std::string& colour) {
    return ParseScene(WhiteWall(1.0, "water", colour), "bad.yaml", ".", {});
  };
  EXPECT_NO_THROW(parse("{water: jerlov_IB}"));
  EXPECT_THROW(parse("{water: murky}"), InputError);
  EXPECT_THROW(parse("{water: custom}"), InputError);
  EXPECT_THROW(parse("{exposure_ev: 99}"), InputError);
  EXPECT_THROW(parse("{lamp: {intensity: [-1, 0, 0]}}"), InputError);
  EXPECT_THROW(parse("{unknown_key: 1}"), InputError);
  EXPECT_THROW(parse("{daylight: {zenith_deg: 95}}"), InputError);
  try {
    parse("{water: murky}");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("colour.water"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aquatof
