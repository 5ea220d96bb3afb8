#pragma once
// `aquatof reconstruct`: one of the pipelines of design.md (pipelines.h: raw, calib, median,
// thesis, exact, pinhole), each a chain of named stages, over a dataset. Stage parameters are
// --set keys (reconstruct_options.h; the table in recon/README.md).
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
  // Optional: a reference capture of the same sensor, housing and water (open water), both
  // rendered with --raw; its mean near-field phasor is subtracted from every frame's raw
  // correlations before the decode (descatter.h).
  std::filesystem::path backscatter;
  std::vector<std::string> overrides;
  bool force = false;
};

struct ReconstructSummary {
  int frames = 0;
  int tracked = 0;
  int resets = 0;
  bool tracking = true;  // fusion.track; false: the dataset's poses were used
  double seconds = 0;
  double frames_per_second = 0;
  std::size_t mesh_triangles = 0;
  std::filesystem::path out;
};

// Runs a pipeline over a dataset and writes mesh.ply, cloud.ply, trajectory.txt, stats.json,
// config.json (and what output.* asks for) into `out` (written to a temporary sibling, renamed
// when complete). Throws
// InputError for bad input (unknown pipeline, missing or corrupt frames, a calibration for
// another sensor, bad --set keys), RuntimeError for failures while writing.
ReconstructSummary Reconstruct(const ReconstructJob& job,
                               const std::function<void(int, int)>& progress = {});

// What tracking did, for a reader: "tracked 29 of 29 after the first frame, 0 resets" (the
// first frame starts the model and is never tracked), "tracking off: the dataset's poses".
std::string TrackingSummary(const ReconstructSummary& summary);

}  // namespace aquatof
