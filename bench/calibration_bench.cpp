// Calibration of the Kinect in its housing: `aquatof calibrate` on 30 rendered board
// images under water (RunCalibration: reading, detection and the Ceres fit), against the issue's
// limit of 30 s on this machine. Timing never decides pass/fail (conventions.md 12).
//
//   build/bench/calibration_bench [--benchmark_filter=ImageOnly]
//
// Before timing, the 30 views are rendered (default noise, 4 spp) into a temporary dataset; the
// same views are also rendered noise-free (16 spp) and both sets are calibrated once, with the
// errors against the rendering's housing printed: the heavy version of
// tests/calibration/rendered_test.cpp (which uses 10 views).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../tests/calibration/calibration_test_util.h"
#include "aquatof/calibration/calibrate_job.h"
#include "aquatof/core/dataset.h"
#include "aquatof/sim/dataset_writer.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
constexpr int kViews = 30;
constexpr double kLimitSeconds = 30.0;

fs::path Root() {
  static const fs::path root =
      fs::temp_directory_path() / ("aquatof_calibration_bench_" + std::to_string(::getpid()));
  return root;
}

// The 30 views (tests/calibration/calibration_test_util.h: BoardPoses, 0.42-0.58 m, tilts to 30
// degrees, over the field of view) of builtin:checkerboard through the default housing tilted
// (1.5, -0.8) degrees, rendered by the simulator into Root()/name.
fs::path RenderViews(const std::string& name, int spp, bool noise) {
  const fs::path dir = Root() / (name + "_scene");
  fs::create_directories(dir);
  std::ostringstream tum;
  tum.precision(12);
  const std::vector<Rigid3> poses = testing::UnderwaterBoardPoses(kViews);
  for (int i = 0; i < kViews; ++i) {
    const Rigid3 w = poses[static_cast<std::size_t>(i)].Inverse();
    tum << i << " " << w.translation.x() << " " << w.translation.y() << " " << w.translation.z()
        << " " << w.rotation.x() << " " << w.rotation.y() << " " << w.rotation.z() << " "
        << w.rotation.w() << "\n";
  }
  std::ofstream(dir / "poses.txt") << tum.str();
  std::ofstream(dir / "scene.yaml")
      << "format: aquatof-scene/1\n"
         "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}, "
         "tilt_deg: [1.5, -0.8]}\n"
         "medium: {kind: water}\n"
         "objects:\n  - asset: builtin:checkerboard\n    pose: {translation_m: [0, 0, 0]}\n"
         "camera: {trajectory: file, path: poses.txt}\n"
      << "render: {samples_per_pixel: " << spp << ", noise: " << (noise ? "true" : "false")
      << "}\n";
  RenderJob job;
  job.scene_file = dir / "scene.yaml";
  job.out = Root() / name;
  RenderDataset(job);
  return job.out;
}

const fs::path& NoisyViews() {
  static const fs::path p = RenderViews("noisy", 4, true);
  return p;
}

CalibrateSummary Run(const fs::path& input, bool use_depth, const fs::path& air = {}) {
  CalibrateJob job;
  job.input = input;
  job.use_depth = use_depth;
  job.air_intrinsics = air;
  job.out = Root() / "calib.json";
  job.force = true;
  return RunCalibration(job);
}

void BM_Calibrate30(benchmark::State& state) {
  const bool use_depth = state.range(0) != 0;
  const fs::path& input = NoisyViews();
  double seconds = 0, detection = 0;
  int boards = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const CalibrateSummary s = Run(input, use_depth);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    detection = s.seconds_detection;
    boards = s.boards;
    benchmark::DoNotOptimize(s.calibration.rms_px);
  }
  state.counters["seconds"] = seconds;
  state.counters["detection_s"] = detection;
  state.counters["boards"] = boards;
  state.counters["ratio_to_30s_limit"] = seconds / kLimitSeconds;
  state.SetLabel(use_depth ? "30 images, detection + depth-aided refractive fit"
                           : "30 images, detection + image-only refractive fit");
}
BENCHMARK(BM_Calibrate30)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3);

// The accuracy of 30-view calibrations, once, given the dataset's true in-air intrinsics.
void ReportAccuracy(const std::string& what, const fs::path& input) {
  const Dataset ds = ReadDataset(input);
  Calibration air;
  air.intrinsics = ds.intrinsics;
  const fs::path air_file = Root() / (what + "_air.json");
  WriteCalibration(air_file, air, true);
  const Eigen::Vector3d normal = FlatPort(ds.housing).normal();
  for (bool depth : {false, true}) {
    const CalibrateSummary s = Run(input, depth, air_file);
    const Housing& h = *s.calibration.housing;
    const std::map<std::string, double> sd = CalibrationStd(s.calibration);
    std::printf(
        "%s, 30 views, %s: normal error %.4f deg (std %.4f), air gap error %+.3f mm "
        "(std %.3f), RMS %.4f px, corner sigma %.4f px%s\n",
        what.c_str(), depth ? "depth-aided" : "image-only",
        testing::AngleDeg(PortNormal(h.tilt_rad), normal), sd.at("normal_deg"),
        1e3 * (h.air_gap_m - ds.housing.air_gap_m), 1e3 * sd.at("air_gap_m"), s.calibration.rms_px,
        s.refractive.corner_sigma_px, s.converged ? "" : " (NOT CONVERGED)");
  }
}

}  // namespace
}  // namespace aquatof

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::filesystem::create_directories(aquatof::Root());
  aquatof::ReportAccuracy("default noise (4 spp)", aquatof::NoisyViews());
  aquatof::ReportAccuracy("noise-free (16 spp)", aquatof::RenderViews("clean", 16, false));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(aquatof::Root());
  return 0;
}
