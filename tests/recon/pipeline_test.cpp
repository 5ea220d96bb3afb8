// The reconstruct pipeline: bad input gives one-line InputErrors and leaves nothing behind;
// tracking loss resets and continues; the outputs have the documented layout.
#include "aquatof/recon/pipeline.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/error.h"
#include "aquatof/core/image_io.h"
#include "aquatof/sim/dataset_writer.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;
using testing::TempDir;
using testing::WriteText;

// A small ideal dataset of the pool wall (3 frames), rendered once per test.
std::filesystem::path RenderSmall(const std::filesystem::path& dir, int frames = 3,
                                  const std::vector<std::string>& extra = {}) {
  const std::filesystem::path scene = dir / "scene.yaml";
  WriteText(scene,
            "format: aquatof-scene/1\n"
            "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
            "medium: {kind: water}\n"
            "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, 0.5]}\n"
            "camera: {trajectory: linear, frames: 3, end_pose: {translation_m: [0.01, 0, 0]}}\n");
  RenderJob job;
  job.scene_file = scene;
  job.out = dir / "data";
  job.frames = frames;
  job.ideal = true;
  job.overrides = extra;
  RenderDataset(job);
  return job.out;
}

ReconstructJob Job(const std::filesystem::path& data, const std::filesystem::path& out,
                   const std::string& pipeline = "exact") {
  ReconstructJob j;
  j.dataset = data;
  j.out = out;
  j.pipeline = pipeline;
  j.overrides = {"tsdf.resolution=128", "tsdf.voxels_per_m=192"};
  return j;
}

void ExpectOneLineAndNothingLeft(const std::string& error, const std::filesystem::path& out) {
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_NE(error, "no error");
  EXPECT_FALSE(std::filesystem::exists(out)) << out;
  for (const auto& e : std::filesystem::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".staging"), std::string::npos) << e.path();
}

TEST(ReconstructPipeline, WritesTheDocumentedOutputs) {
  // Oracle: the output contract of issue 3 (mesh.ply, cloud.ply, trajectory.txt in TUM format,
  // stats.json per frame and per stage, config.json with the git revision).
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  ReconstructJob job = Job(data, tmp.path() / "out");
  job.overrides.push_back("output.obj=true");
  job.overrides.push_back("output.stl=true");
  const ReconstructSummary s = Reconstruct(job);
  EXPECT_EQ(s.frames, 3);
  for (const char* f : {"mesh.ply", "mesh.obj", "mesh.stl", "cloud.ply", "trajectory.txt",
                        "stats.json", "config.json"})
    EXPECT_TRUE(std::filesystem::exists(tmp.path() / "out" / f)) << f;
  EXPECT_GT(s.mesh_triangles, 1000u);
  const auto stats = nlohmann::json::parse(std::ifstream(tmp.path() / "out" / "stats.json"));
  EXPECT_EQ(stats["per_frame"].size(), 3u);
  EXPECT_TRUE(stats["ms_per_frame"].contains("integrate"));
  const auto config = nlohmann::json::parse(std::ifstream(tmp.path() / "out" / "config.json"));
  EXPECT_TRUE(config["generator"].contains("git_revision"));
  int lines = 0;
  std::ifstream t(tmp.path() / "out" / "trajectory.txt");
  for (std::string l; std::getline(t, l);) lines += !l.empty() && l[0] != '#';
  EXPECT_EQ(lines, 3);
}

TEST(ReconstructPipeline, BadInputIsOneLineAndLeavesNothingBehind) {
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  const auto out = tmp.path() / "out";
  // Unknown pipeline.
  ExpectOneLineAndNothingLeft(ErrorOf([&] { Reconstruct(Job(data, out, "magic")); }), out);
  // The thesis's pipelines need a pinhole calibration.
  ExpectOneLineAndNothingLeft(ErrorOf([&] { Reconstruct(Job(data, out, "thesis")); }), out);
  // An unknown --set key.
  ReconstructJob bad_key = Job(data, out);
  bad_key.overrides.push_back("tsdf.resolutio=64");
  const std::string key_error = ErrorOf([&] { Reconstruct(bad_key); });
  EXPECT_NE(key_error.find("tsdf.resolutio"), std::string::npos) << key_error;
  ExpectOneLineAndNothingLeft(key_error, out);
  // A calibration for another sensor.
  Calibration other;
  other.intrinsics.width_px = 640;
  other.intrinsics.height_px = 480;
  WriteCalibration(tmp.path() / "other.json", other, false);
  ReconstructJob wrong_sensor = Job(data, out, "calib");
  wrong_sensor.calib = tmp.path() / "other.json";
  const std::string sensor_error = ErrorOf([&] { Reconstruct(wrong_sensor); });
  EXPECT_NE(sensor_error.find("640x480"), std::string::npos) << sensor_error;
  ExpectOneLineAndNothingLeft(sensor_error, out);
  // A missing frame.
  std::filesystem::remove(data / "depth" / "000001.png");
  const std::string missing = ErrorOf([&] { Reconstruct(Job(data, out)); });
  EXPECT_NE(missing.find("000001.png"), std::string::npos) << missing;
  ExpectOneLineAndNothingLeft(missing, out);
}

TEST(ReconstructPipeline, CorruptAndWrongResolutionFramesAreInputErrors) {
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  const auto out = tmp.path() / "out";
  WriteText(data / "depth" / "000002.png", "this is not a png");
  const std::string corrupt = ErrorOf([&] { Reconstruct(Job(data, out)); });
  EXPECT_NE(corrupt.find("000002.png"), std::string::npos) << corrupt;
  ExpectOneLineAndNothingLeft(corrupt, out);
  ImageU16 small;
  small.width = 320;
  small.height = 240;
  small.pixels.assign(320 * 240, 500);
  WritePng16(data / "depth" / "000002.png", small);
  const std::string resolution = ErrorOf([&] { Reconstruct(Job(data, out)); });
  EXPECT_NE(resolution.find("320x240"), std::string::npos) << resolution;
  ExpectOneLineAndNothingLeft(resolution, out);
}

TEST(ReconstructPipeline, TrackingLossResetsAndContinues) {
  // Oracle: a frame with no valid depth at all cannot be tracked; fusion must report the loss,
  // reset (the thesis's "Reset Mesh"), log the event, and go on to the next frame without
  // throwing.
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  ImageU16 empty;
  empty.width = 512;
  empty.height = 424;
  empty.pixels.assign(512 * 424, 0);
  WritePng16(data / "depth" / "000001.png", empty);
  const ReconstructSummary s = Reconstruct(Job(data, tmp.path() / "out"));
  EXPECT_EQ(s.frames, 3);
  EXPECT_GE(s.resets, 1);
  const auto stats = nlohmann::json::parse(std::ifstream(tmp.path() / "out" / "stats.json"));
  EXPECT_GE(stats["events"].size(), 1u);
  EXPECT_EQ(stats["per_frame"][1]["tracking"], "lost");
}

}  // namespace
}  // namespace aquatof
