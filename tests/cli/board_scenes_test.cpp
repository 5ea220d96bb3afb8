// The shipped board scenes (scenes/board_air.yaml, scenes/board_water.yaml) give the
// calibrations README.md's recipe promises: rendered by `aquatof render`, calibrated by `aquatof
// calibrate --model pinhole`, with no warning. Oracles: in air the rendered camera's intrinsics
// (the Kinect v2 preset) within 4 of the fit's standard deviations (the std is the covariance
// scaled by the residuals, so it carries the rendered noise); under water the flat port's
// paraxial magnification, fx and fy = n_water x the in-air ones (the pinhole absorbs the
// refraction near its boards: E8 measured x1.3276-1.3289 for this 2 mm gap, so 0.3 % holds
// it) and the principal point of an untilted port, the in-air one, within 4 std. And a known-bad
// set (8 boards in the middle of the image, as an orbit about the board gives) is written, exit
// 0, with the warnings on stderr.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/rigid.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

class BoardScenes : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("aquatof_BoardScenes_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  testing::CommandResult Aquatof(const std::string& args) {
    return testing::RunAquatof(args, root_ / "logs");
  }

  // Renders `scene`, calibrates the pinhole model; the result, checked to be written.
  Calibration RenderAndCalibrate(const fs::path& scene, const std::string& name,
                                 testing::CommandResult* calibrate) {
    const testing::CommandResult render = Aquatof("render '" + scene.string() + "' --out '" +
                                                  (root_ / name).string() + "' --threads 2");
    EXPECT_EQ(render.exit_code, 0) << render.err;
    *calibrate = Aquatof("calibrate '" + (root_ / name).string() + "' --model pinhole --out '" +
                         (root_ / (name + ".json")).string() + "'");
    EXPECT_EQ(calibrate->exit_code, 0) << calibrate->err;
    return ReadCalibration(root_ / (name + ".json"));
  }

  fs::path root_;
};

const fs::path kScenes = fs::path(AQUATOF_SOURCE_DIR) / "scenes";

TEST_F(BoardScenes, InAirTheCalibrationIsTheCamerasLens) {
  testing::CommandResult r;
  const Calibration c = RenderAndCalibrate(kScenes / "board_air.yaml", "air", &r);
  EXPECT_EQ(r.err, "");  // no warning
  EXPECT_NE(r.out.find("board found in 18"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("std "), std::string::npos) << r.out;
  const Intrinsics truth = Intrinsics::KinectV2();
  const Intrinsics& k = c.intrinsics;
  const std::pair<const char*, std::pair<double, double>> params[] = {
      {"fx", {k.fx_px, truth.fx_px}}, {"fy", {k.fy_px, truth.fy_px}},
      {"cx", {k.cx_px, truth.cx_px}}, {"cy", {k.cy_px, truth.cy_px}},
      {"k1", {k.k1, truth.k1}},       {"k2", {k.k2, truth.k2}},
      {"p1", {k.p1, truth.p1}},       {"p2", {k.p2, truth.p2}},
      {"k3", {k.k3, truth.k3}}};
  for (const auto& [key, values] : params) {
    EXPECT_LT(std::abs(values.first - values.second), 4 * c.std.at(key)) << key;
    std::printf("air %s %.5f (truth %.5f, std %.5f)\n", key, values.first, values.second,
                c.std.at(key));
  }
}

TEST_F(BoardScenes, UnderWaterTheFocalLengthIsScaledByTheWatersIndex) {
  testing::CommandResult r;
  const Calibration c = RenderAndCalibrate(kScenes / "board_water.yaml", "water", &r);
  EXPECT_EQ(r.err, "");  // no warning
  EXPECT_NE(r.out.find("board found in 18"), std::string::npos) << r.out;
  const double n = ReadDataset(root_ / "water").housing.outside.n_phase;
  const Intrinsics truth = Intrinsics::KinectV2();
  const Intrinsics& k = c.intrinsics;
  EXPECT_NEAR(k.fx_px / (n * truth.fx_px), 1.0, 0.003);
  EXPECT_NEAR(k.fy_px / (n * truth.fy_px), 1.0, 0.003);
  EXPECT_LT(std::abs(k.cx_px - truth.cx_px), 4 * c.std.at("cx"));
  EXPECT_LT(std::abs(k.cy_px - truth.cy_px), 4 * c.std.at("cy"));
  std::printf("water: fx / (n fx_air) %.5f, fy %.5f, cx %.2f (std %.2f), cy %.2f (std %.2f)\n",
              k.fx_px / (n * truth.fx_px), k.fy_px / (n * truth.fy_px), k.cx_px, c.std.at("cx"),
              k.cy_px, c.std.at("cy"));
}

TEST_F(BoardScenes, BoardsInTheMiddleOfTheImageAreWrittenWithWarnings) {
  // 8 tilted boards in air, at most 2 cm off the axis at 0.45-0.55 m.
  {
    std::ofstream scene(root_ / "orbit.yaml");
    scene << "format: aquatof-scene/1\nmedium: {kind: air}\nobjects:\n"
             "  - asset: builtin:checkerboard\n    pose: {translation_m: [0, 0, 0]}\n"
             "camera: {trajectory: file, path: orbit.txt}\n";
    std::ofstream poses(root_ / "orbit.txt");
    poses.precision(12);
    for (int i = 0; i < 8; ++i) {
      // camera_from_board: tilted by 20 deg about an axis turning with i, the board's centre
      // at most 2 cm off the axis; the file holds world_from_camera (TUM).
      const double a = 2 * M_PI * i / 8;
      Rigid3 camera_from_board;
      camera_from_board.rotation = Eigen::Quaterniond(
          RotationFromXyzFixed(Eigen::Vector3d(std::cos(a), std::sin(a), 0) * (20 * kDegToRad)));
      camera_from_board.translation =
          Eigen::Vector3d(0.02 * std::cos(a), 0.02 * std::sin(a), 0.45 + 0.015 * i);
      const Rigid3 w = camera_from_board.Inverse();
      poses << i << ' ' << w.translation.x() << ' ' << w.translation.y() << ' ' << w.translation.z()
            << ' ' << w.rotation.x() << ' ' << w.rotation.y() << ' ' << w.rotation.z() << ' '
            << w.rotation.w() << '\n';
    }
  }
  testing::CommandResult r;
  RenderAndCalibrate(root_ / "orbit.yaml", "orbit", &r);
  EXPECT_NE(r.err.find("aquatof: warning: the boards do not cover the image"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("aquatof: warning: the distortion is ill-conditioned"), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(root_ / "orbit.json"));
  std::printf("%s", r.err.c_str());
}

}  // namespace
}  // namespace aquatof
