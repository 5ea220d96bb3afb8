#pragma once
// The calibration JSON (design.md, "Calibration"): written by `aquatof calibrate`, read by
// `aquatof reconstruct --calib`.
//   {"format": "aquatof-calibration/1", "model": "pinhole" | "refractive",
//    "sensor": {"width": 512, "height": 424},
//    "intrinsics": {"fx","fy","cx","cy","k1","k2","p1","p2","k3"},
//    "housing": {"air_gap_m", "thickness_m", "normal_in_camera": [x,y,z], "n_water",
//                "n_water_group", "n_port", "n_port_group"},          (refractive only)
//    "std": {same keys as intrinsics and housing, where estimated},
//    "rms_px": .., "images": [{"name", "rms_px", "corners"}], "failed_images": [names]}
// Indices are relative to air.
#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aquatof/core/camera.h"
#include "aquatof/core/port.h"

namespace aquatof {

inline constexpr const char* kCalibrationFormat = "aquatof-calibration/1";

struct CalibrationHousing {
  double air_gap_m = 0.002;
  double thickness_m = 0.003;
  Eigen::Vector3d normal_in_camera = Eigen::Vector3d::UnitZ();
  double n_water = 1.3274;        // phase, relative to air
  double n_water_group = 1.3412;  // group, relative to air
  double n_port = 1.4831;
  double n_port_group = 1.4959;
};

struct CalibrationImageReport {
  std::string name;
  double rms_px = 0;
  int corners = 0;
};

struct Calibration {
  std::string model = "pinhole";  // pinhole | refractive
  Intrinsics intrinsics;
  std::optional<CalibrationHousing> housing;  // refractive only
  std::map<std::string, double> std;          // standard deviations of the estimates
  double rms_px = 0;
  std::vector<CalibrationImageReport> images;
  std::vector<std::string> failed_images;
};

// Throws InputError naming the file and key on anything missing or malformed, and if
// `expected_width/height` (when > 0) differ from the calibration's sensor ("a calibration for
// another sensor").
Calibration ReadCalibration(const std::filesystem::path& path, int expected_width = 0,
                            int expected_height = 0);
// Written atomically; refuses an existing file unless force.
void WriteCalibration(const std::filesystem::path& path, const Calibration& c, bool force);

// The flat port a calibration's housing describes: `base` (which supplies what a calibration does
// not hold, e.g. a dataset's window) with the calibrated air gap, thickness, tilt and indices.
FlatPort::Options PortOptionsFromHousing(const CalibrationHousing& h,
                                         FlatPort::Options base = FlatPort::Options{});

// What a refractive calibration takes as known of a housing `o`: the port's thickness and the
// port's and water's indices. The air gap and the port normal, which it estimates, keep
// CalibrationHousing's defaults (the truth of a simulated housing does not leak into a start).
CalibrationHousing NominalHousing(const FlatPort::Options& o);

}  // namespace aquatof
