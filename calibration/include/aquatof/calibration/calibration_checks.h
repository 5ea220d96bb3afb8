#pragma once
// Checks of a calibration that fits its corners but may not serve the whole image. `aquatof
// calibrate` still writes the file (exit 0) and prints each warning on stderr.
//   - The lens folds inside the image (core/lens_check.h): reconstruct's undistortion fails
//     beyond the fold.
//   - A distortion coefficient the views do not determine: its standard deviation is more than
//     half its value while the value moves an image corner by more than 1 px (a k3 of -23 with
//     a std of 19 from an orbit at one distance fits its corners to 0.09 px and bends the rest
//     of the image).
//   - The detected corners leave cells of a 3 x 3 grid over the image empty: the distortion
//     there is extrapolated.
// Each warning is one line saying what is wrong and what views would fix it.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/core/calibration_file.h"

namespace aquatof {

std::optional<std::string> LensFoldWarning(const Intrinsics& k);

// std: the intrinsics' standard deviations by calib.json key ("k1", "k2", "p1", "p2", "k3");
// a coefficient without one is not judged.
std::vector<std::string> DistortionConditionWarnings(const Intrinsics& k,
                                                     const std::map<std::string, double>& std);

// The cells of a 3 x 3 grid over a width x height image holding no detected corner of the views,
// by name ("top-left", "top", ..., "centre", ..., "bottom-right"), in row order.
std::vector<std::string> EmptyImageCells(const std::vector<BoardView>& views, int width,
                                         int height);
std::optional<std::string> CoverageWarning(const std::vector<BoardView>& views, int width,
                                           int height);

// All of the above for a calibration made from the views (its intrinsics and their std: for
// the refractive model the in-air ones).
std::vector<std::string> CalibrationWarnings(const Calibration& c,
                                             const std::vector<BoardView>& views);

}  // namespace aquatof
