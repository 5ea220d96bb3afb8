#pragma once
// Shared truth for the calibration tests: the housing of the simulator's defaults with a tilted
// port, and the exact camera model built from it through core/.
#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/core/calibration_file.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/port.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rigid.h"

namespace aquatof::testing {

// Air-relative indices of the simulator at 850 nm, 20 C (dataset.json's values).
inline CalibrationHousing TrueHousing(double tilt_x_deg = 1.5, double tilt_y_deg = -0.8,
                                      double air_gap_m = 0.002) {
  CalibrationHousing h;
  h.air_gap_m = air_gap_m;
  h.thickness_m = 0.003;
  h.normal_in_camera = PortNormalFromTilt(tilt_x_deg * kDegToRad, tilt_y_deg * kDegToRad);
  return h;
}

inline FlatPort::Options PortOptions(const CalibrationHousing& h) {
  FlatPort::Options o;
  o.air_gap_m = h.air_gap_m;
  o.thickness_m = h.thickness_m;
  o.tilt_rad = TiltFromNormal(h.normal_in_camera);
  o.port.n_phase = h.n_port;
  o.port.n_group = h.n_port_group;
  o.outside.n_phase = h.n_water;
  o.outside.n_group = h.n_water_group;
  return o;
}

// Angle between two unit normals, degrees.
inline double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDegToRad;
}

// Board poses at two working distances under water (within the Kinect's valid 0.39-0.65 m),
// tilted up to `max_tilt_deg`, spread over the field of view.
inline std::vector<Rigid3> TwoDistancePoses(int count, double near_m = 0.42, double far_m = 0.56,
                                            double max_tilt_deg = 25.0) {
  std::vector<Rigid3> near = CalibrationBoardPoses(near_m, max_tilt_deg, count - count / 2);
  const std::vector<Rigid3> far = CalibrationBoardPoses(far_m, max_tilt_deg, count / 2);
  near.insert(near.end(), far.begin(), far.end());
  return near;
}

}  // namespace aquatof::testing
