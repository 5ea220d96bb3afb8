#pragma once
// The housing most tests use, with media.h's indices (relative to air) rather than typed-in
// ones: 2 mm air gap, 3 mm PMMA, fresh water at 20 C, the Kinect's 850 nm (OpticalConditions'
// defaults), the port untilted unless `tilt_rad` is given, no window.
#include <Eigen/Core>

#include "aquatof/core/housing.h"

namespace aquatof::testing {

inline Housing WaterHousing(double air_gap_m = 0.002, double thickness_m = 0.003,
                            const Eigen::Vector2d& tilt_rad = Eigen::Vector2d::Zero()) {
  Housing h = NominalHousingAt(OpticalConditions{}, "water", "pmma");
  h.air_gap_m = air_gap_m;
  h.thickness_m = thickness_m;
  h.tilt_rad = tilt_rad;
  return h;
}

// The same port in air (air outside: indices exactly 1).
inline Housing AirHousing(double air_gap_m = 0.002, double thickness_m = 0.003) {
  Housing h = NominalHousingAt(OpticalConditions{}, "air", "pmma");
  h.air_gap_m = air_gap_m;
  h.thickness_m = thickness_m;
  return h;
}

}  // namespace aquatof::testing
