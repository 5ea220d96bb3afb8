#include "aquatof/core/colour_camera.h"

#include <sstream>

#include "aquatof/core/error.h"

namespace aquatof {

Intrinsics KinectV2ColourIntrinsics() {
  Intrinsics k;
  k.width_px = 1920;
  k.height_px = 1080;
  k.fx_px = 1081.372;
  k.fy_px = 1081.372;
  k.cx_px = 959.5;
  k.cy_px = 539.5;
  k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0.0;
  return k;
}

Rigid3 KinectV2IrFromColour() {
  Rigid3 p;
  p.translation = Eigen::Vector3d(0.052, 0.0, 0.0);
  return p;
}

Housing HousingSeenFrom(const Housing& ir_housing, const Rigid3& ir_from_camera) {
  Housing h = ir_housing;
  h.window_width_m = 0.0;
  h.window_height_m = 0.0;
  if (!h.present) return h;
  const Eigen::Vector3d n_ir = PortNormal(ir_housing.tilt_rad);
  const double gap = ir_housing.air_gap_m - n_ir.dot(ir_from_camera.translation);
  if (!(gap > 0)) {
    std::ostringstream msg;
    msg << "the camera's centre lies " << -gap * 1e3
        << " mm beyond the port's inner face; it must be behind it";
    throw InputError("", 0, "colour.ir_from_colour", msg.str());
  }
  h.air_gap_m = gap;
  h.tilt_rad = TiltOfNormal(ir_from_camera.rotation.conjugate() * n_ir);
  h.sigma = HousingSigma{};
  return h;
}

PortCamera::PortCamera(const Intrinsics& intrinsics, const FlatPort& port)
    : intrinsics_(intrinsics), port_(port) {
  intrinsics_.Check();
}

FlatPort::Trace PortCamera::Ray(double u, double v) const {
  const UndistortResult r = Undistort(intrinsics_, DistortedFromPixel(intrinsics_, u, v));
  if (!r.converged) return FlatPort::Trace{};
  return port_.TraceFrom(Eigen::Vector3d::Zero(), RayFromUndistorted(r.xu), true, false);
}

PortCamera::Projection PortCamera::Project(const Eigen::Vector3d& point) const {
  Projection out;
  const PortProjection p = ProjectThroughPort(intrinsics_, port_, point);
  out.status = p.status;
  if (p.status != RayStatus::kOk) return out;
  out.pixel = p.pixel;
  if (!InImageT(out.pixel.x(), out.pixel.y(), intrinsics_.width_px - 0.5,
                intrinsics_.height_px - 0.5)) {
    out.status = RayStatus::kBlockedByFrame;
    return out;
  }
  out.exit_point = p.connection.trace.exit_point;
  out.outside_length_m = p.connection.outside_length_m;
  return out;
}

}  // namespace aquatof
