#pragma once
// `aquatof calibrate`: board images in, calib.json out (design.md, "Calibration").
//   INPUT is a dataset directory (dataset.json: IR images in ir/, depth in depth/, the device's
//   intrinsics and the nominal housing) or a folder of PNG images (16-bit IR amplitude, or
//   8-bit, scaled to 16), taken in name order.
//   --model pinhole: OpenCV's pinhole + Brown-Conrady (the thesis's way; in air this is the
//   in-air calibration that --air-intrinsics takes).
//   --model refractive: the flat-port model in Ceres (refractive.h). In-air intrinsics from
//   --air-intrinsics (a pinhole calib.json), else a dataset's own (the device's factory values),
//   both kept fixed; for a folder without --air-intrinsics they start from the under-water
//   pinhole solution and are refined. The port thickness and the indices are the dataset's
//   nominal values (a folder: 3 mm PMMA, fresh water at 20 C, 850 nm).
//   --use-depth (datasets only): adds the ToF range residuals of the board plane.
// Nothing here prints; the summary carries what the CLI reports.
#include <filesystem>
#include <string>
#include <vector>

#include "aquatof/calibration/detection.h"
#include "aquatof/calibration/refractive.h"
#include "aquatof/core/calibration_file.h"

namespace aquatof {

struct CalibrateJob {
  std::filesystem::path input;           // dataset directory or image folder
  std::string board = "7x8:0.030";       // --board
  std::string model = "refractive";      // --model: pinhole | refractive
  std::filesystem::path air_intrinsics;  // --air-intrinsics (empty: see above)
  bool use_depth = false;                // --use-depth
  std::filesystem::path out;             // --out calib.json
  bool force = false;                    // --force
  int threads = 0;                       // detection threads (0 = all); never changes the output
  int depth_stride_px = 4;               // ToF samples on every 4th pixel in u and v
  int min_boards = 3;                    // fewer detected boards is bad input
  DetectionOptions detection;
  RefractiveCalibrationOptions refractive;
};

struct CalibrateImageResult {
  std::string name;
  bool found = false;
  std::string message;  // why not, when not found
  int corners = 0;
  double rms_px = 0;  // reprojection RMS of this image in the final fit
  int depth_samples = 0;
};

struct CalibrateSummary {
  Calibration calibration;  // what was written to `out`
  std::vector<CalibrateImageResult> images;
  int boards = 0;         // images with a detected board
  bool converged = true;  // false: nothing was written (see solver_brief / solver_report)
  std::string solver_brief, solver_report;
  std::string intrinsics_source;  // "--air-intrinsics FILE", "dataset.json", "pinhole start"
  RefractiveCalibrationResult refractive;  // the refractive fit's details (model refractive)
  double seconds_detection = 0, seconds_solve = 0;
};

// Runs the calibration and writes job.out atomically (refusing an existing file without force)
// unless the solver did not converge. Throws InputError for bad input: a missing or empty
// INPUT, images of different sizes, a bad --board, too few images with a detected board (every
// detection failing included; the message lists why), degenerate board poses, --use-depth
// without depth images, an --air-intrinsics file that is not a pinhole calibration.
CalibrateSummary RunCalibration(const CalibrateJob& job);

}  // namespace aquatof
