#pragma once
// `aquatof reconstruct`: the pipelines of design.md, each a chain of named stages:
//   raw     fusion only (the device's factory intrinsics, no corrections)
//   calib   + camera calibration (a pinhole calibration JSON, --calib)
//   median  + median filter
//   thesis  + the thesis's ToF and refraction corrections (Anwer 2017, section 3.3)
//   exact   our refractive inverse (calibration: the refractive JSON, else the dataset's housing)
//           + median filter + refraction-aware fusion
//   pinhole an under-water pinhole calibration (--calib) + median filter + the ToF correction a
//           pinhole can make (PinholeTofCorrection: the range along its rays); the thesis's
//           model with its ToF correction made exact, to isolate the pinhole's own error (E8)
// Stage parameters are overridable with --set (keys in recon/README.md).
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace aquatof {

struct ReconstructJob {
  std::filesystem::path dataset;
  std::string pipeline = "exact";
  std::filesystem::path out;
  std::filesystem::path calib;  // optional
  std::vector<std::string> overrides;
  bool force = false;
};

struct ReconstructSummary {
  int frames = 0;
  int tracked = 0;
  int resets = 0;
  double seconds = 0;
  double frames_per_second = 0;
  std::size_t mesh_triangles = 0;
  std::filesystem::path out;
};

// The pipeline names, in order.
const std::vector<std::string>& PipelineNames();
// Whether a pipeline needs a pinhole calibration (--calib, model pinhole): calib, median, thesis,
// pinhole.
bool NeedsPinholeCalibration(const std::string& pipeline);

// Runs a pipeline over a dataset and writes mesh.ply, cloud.ply, trajectory.txt, stats.json and
// config.json into `out` (written to a temporary sibling, renamed when complete). Throws
// InputError for bad input (unknown pipeline, missing or corrupt frames, a calibration for
// another sensor, bad --set keys), RuntimeError for failures while writing.
ReconstructSummary Reconstruct(const ReconstructJob& job,
                               const std::function<void(int, int)>& progress = {});

}  // namespace aquatof
