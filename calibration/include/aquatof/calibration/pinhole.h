#pragma once
// Pinhole + Brown-Conrady calibration the thesis's way (its section 3.3.1: a checkerboard,
// OpenCV-style intrinsic calibration, also under water, where the pinhole absorbs the
// refraction only near the calibration distance), from exact or detected board corners.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rigid.h"

namespace aquatof {

struct BoardView {
  std::string name;
  std::vector<Eigen::Vector3d> object_points;  // board frame, metres (z = 0)
  std::vector<Eigen::Vector2d> image_points;   // pixels
};

struct PinholeCalibrationOptions {
  bool fix_k3 = false;
  bool zero_tangential = false;
  void Check() const {}
};

// The least-squares pinhole + Brown-Conrady fit of OpenCV's calibrateCamera (its model, its
// closed-form start, its unweighted pixel residuals) over the views (at least 3, each with >= 6
// corners of the board's z = 0 plane; InputError if there are too few), solved by Ceres on one
// thread: the result is a function of the views alone, the same in every call and process.
// The result's model is "pinhole", with per-image RMS and the intrinsics' standard deviations
// (the covariance scaled by the residual variance).
Calibration CalibratePinhole(const std::vector<BoardView>& views, int width, int height,
                             const PinholeCalibrationOptions& options);

// Exact corner positions of a board seen through the camera in its housing, for each
// camera_from_board pose (corners whose ray misses the window or the image are dropped).
std::vector<BoardView> SyntheticBoardViews(const RefractiveCamera& camera,
                                           const std::vector<Eigen::Vector3d>& corners_in_board,
                                           const std::vector<Rigid3>& camera_from_board);

// A set of board poses a careful operator would use at a working distance: the board facing
// the camera, tilted up to `max_tilt_deg` about both axes and moved across the field of view.
std::vector<Rigid3> CalibrationBoardPoses(double distance_m, double max_tilt_deg, int count);

}  // namespace aquatof
