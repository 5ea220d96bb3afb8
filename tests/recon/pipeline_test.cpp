// The reconstruct pipeline: bad input gives one-line InputErrors and leaves nothing behind;
// tracking loss resets and continues; the outputs have the documented layout.
#include "aquatof/recon/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/error.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/recon/reconstruct_options.h"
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
  // config.json records every registered key at its dotted path (the truncation as fusion
  // resolved it), the version of the build and the seed of the dataset.
  EXPECT_EQ(config["generator"]["version"], AQUATOF_PROJECT_VERSION);
  const auto dataset = nlohmann::json::parse(std::ifstream(data / "dataset.json"));
  EXPECT_EQ(config["dataset_seed"], dataset["seed"]);
  ReconstructOptions defaults;
  OptionRegistry registry("reconstruct");
  RegisterReconstructOptions(registry, &defaults);
  for (const auto& option : registry.options()) {
    std::string pointer = "/" + option->key();
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    EXPECT_TRUE(config.contains(nlohmann::json::json_pointer(pointer))) << option->key();
  }
  EXPECT_EQ(config["tsdf"]["resolution"], 128);  // the job's override
  EXPECT_EQ(config["output"]["obj"], true);
  EXPECT_DOUBLE_EQ(config["tsdf"]["truncation_m"].get<double>(), 4.0 / 192.0);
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

// Oracle: the renderer's ground truth (exr/ true_x, true_y, true_z: the point each pixel-centre
// ray hits) for the points, and core's pixel ray (the exit point on the port) for the range.
// The depth PNGs are whole millimetres of reported Z, about 0.4 mm of distance in water; the
// median filter of a plane moves a pixel by at most that again: 2 mm per pixel, and the median
// over the frame within 0.5 mm.
TEST(ReconstructPipeline, CorrectedFramesAreTheTruePointsAndRangesAlongTheTrueRays) {
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  ReconstructJob job = Job(data, tmp.path() / "out");
  job.overrides.push_back("output.points=true");
  job.overrides.push_back("output.range=true");
  Reconstruct(job);
  const Dataset dataset = ReadDataset(data);
  const RefractiveCamera camera(dataset.intrinsics, FlatPort(dataset.housing));
  for (const char* name : {"000000", "000001", "000002"}) {
    const ExrImage out = ReadExr(tmp.path() / "out" / "corrected" / (std::string(name) + ".exr"));
    const ExrImage truth = ReadExr(data / "exr" / (std::string(name) + ".exr"));
    ASSERT_EQ(out.width, 512);
    ASSERT_EQ(out.height, 424);
    const ExrChannel *x = out.Find("x"), *y = out.Find("y"), *z = out.Find("z"),
                     *range = out.Find("range");
    ASSERT_TRUE(x && y && z && range);
    const ExrChannel *tx = truth.Find("true_x"), *ty = truth.Find("true_y"),
                     *tz = truth.Find("true_z");
    std::vector<double> point_errors, range_errors;
    int valid = 0;
    for (int v = 0; v < out.height; ++v)
      for (int u = 0; u < out.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * out.width + u;
        const bool has_point = std::isfinite(x->pixels[i]);
        EXPECT_EQ(has_point, range->pixels[i] > 0) << u << "," << v;
        if (!has_point || !(tz->pixels[i] > 0)) continue;
        ++valid;
        const Eigen::Vector3d p(x->pixels[i], y->pixels[i], z->pixels[i]);
        const Eigen::Vector3d t(tx->pixels[i], ty->pixels[i], tz->pixels[i]);
        point_errors.push_back((p - t).norm());
        RefractiveCamera::SampleRay ray;
        camera.TraceSample(u, v, 0, 0, &ray);
        range_errors.push_back(
            std::abs(static_cast<double>(range->pixels[i]) - (t - ray.exit_point).norm()));
      }
    ASSERT_GT(valid, 512 * 424 / 2) << name;
    for (std::vector<double>* e : {&point_errors, &range_errors}) {
      std::sort(e->begin(), e->end());
      EXPECT_LT(e->back(), 0.002) << name;
      EXPECT_LT((*e)[e->size() / 2], 0.0005) << name;
    }
  }
  // A pinhole pipeline's rays start at the centre of projection: the range is |point|.
  ReconstructJob raw = Job(data, tmp.path() / "raw", "raw");
  raw.overrides.push_back("output.points=true");
  raw.overrides.push_back("output.range=true");
  raw.overrides.push_back("frames.count=1");
  Reconstruct(raw);
  const ExrImage r = ReadExr(tmp.path() / "raw" / "corrected" / "000000.exr");
  const ExrChannel *x = r.Find("x"), *y = r.Find("y"), *z = r.Find("z"), *range = r.Find("range");
  for (std::size_t i = 0; i < range->pixels.size(); i += 97) {
    if (!(range->pixels[i] > 0)) continue;
    const Eigen::Vector3d p(x->pixels[i], y->pixels[i], z->pixels[i]);
    EXPECT_NEAR(p.norm(), static_cast<double>(range->pixels[i]), 1e-5) << i;
  }
  EXPECT_FALSE(std::filesystem::exists(tmp.path() / "raw" / "corrected" / "000001.exr"));
}

// What the summary line says about tracking (the first frame starts the model, so N frames
// have N - 1 to track; with tracking off nothing is tracked and that is not a failure).
TEST(ReconstructPipeline, TrackingSummaryCountsTheTrackableFrames) {
  ReconstructSummary s;
  s.frames = 30;
  s.tracked = 29;
  s.resets = 0;
  EXPECT_EQ(TrackingSummary(s), "tracked 29 of 29 after the first frame, 0 resets");
  s.tracked = 22;
  s.resets = 1;
  EXPECT_EQ(TrackingSummary(s), "tracked 22 of 29 after the first frame, 1 reset");
  s.tracking = false;
  s.tracked = 0;
  EXPECT_EQ(TrackingSummary(s), "tracking off: the dataset's poses");
  TempDir tmp;
  const auto data = RenderSmall(tmp.path());
  ReconstructJob job = Job(data, tmp.path() / "out");
  job.overrides.push_back("fusion.track=false");
  const ReconstructSummary off = Reconstruct(job);
  EXPECT_FALSE(off.tracking);
  EXPECT_EQ(TrackingSummary(off), "tracking off: the dataset's poses");
}

}  // namespace
}  // namespace aquatof
