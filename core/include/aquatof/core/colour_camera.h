#pragma once
// The Kinect v2 colour camera: its own lens (pinhole + Brown-Conrady, camera.h) at its own place
// behind the IR camera's flat port, looking through the same plate (physics.md section 2 for the
// port). Camera frames as camera.h's (+x right, +y down, +z forward), metres.
//
// Defaults (scenes/README.md, "colour"): the factory colour parameters libfreenect2 reads from a
// Kinect v2 (Freenect2Device::ColorCameraParams) are fx = fy = 1081.372 px, cx = 959.5 px,
// cy = 539.5 px for 1920 x 1080 and no lens-distortion coefficients (the device's depth-to-colour
// polynomial absorbs them), and its registration shifts colour by shift_m / Z with
// shift_m = 52 mm (libfreenect2 registration.cpp): a baseline of 52 mm along the IR camera's x
// axis, the colour lens being to the right of the IR lens as the camera looks.
#include <Eigen/Core>

#include "aquatof/core/camera.h"
#include "aquatof/core/housing.h"
#include "aquatof/core/port.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rigid.h"

namespace aquatof {

Intrinsics KinectV2ColourIntrinsics();
// The colour camera's pose in the IR camera's frame (ir_from_colour): 52 mm along +x, no rotation.
Rigid3 KinectV2IrFromColour();

// The same flat port seen from a camera at ir_from_camera (its centre of projection behind the
// inner face): the port normal in that camera's frame (as tilt), the air gap the distance from
// its centre to the inner face along the normal, thickness and indices unchanged and no window
// (the IR housing's window is the IR lens's aperture in the plate, not this camera's). Throws
// InputError if the centre is not behind the inner face.
Housing HousingSeenFrom(const Housing& ir_housing, const Rigid3& ir_from_camera);

// A lens behind a flat port without per-pixel tables (RefractiveCamera holds tables, which a
// 1920 x 1080 image would make hundreds of megabytes): each ray is undistorted and traced when
// asked for.
class PortCamera {
 public:
  PortCamera(const Intrinsics& intrinsics, const FlatPort& port);
  const Intrinsics& intrinsics() const { return intrinsics_; }
  const FlatPort& port() const { return port_; }
  // The ray of continuous pixel position (u, v) (integer = pixel centre) through the port, in this
  // camera's frame: status kOk or why it does not leave the port.
  FlatPort::Trace Ray(double u, double v) const;
  // The pixel position of the air ray reaching a point in the outside medium (this camera's
  // frame) and the geometric length from the port's outer face to the point; status != kOk if
  // the point is not beyond the port, its ray hits the housing frame, or it lies outside the
  // image.
  struct Projection {
    RayStatus status = RayStatus::kPointNotBeyondPort;
    Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
    Eigen::Vector3d exit_point = Eigen::Vector3d::Zero();
    double outside_length_m = 0;
  };
  Projection Project(const Eigen::Vector3d& point_in_camera) const;

 private:
  Intrinsics intrinsics_;
  FlatPort port_;
};

}  // namespace aquatof
