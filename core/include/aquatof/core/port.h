#pragma once
// The flat-port housing: a stack of parallel planar layers (air gap, port, outside medium) in
// front of the camera's centre of projection (physics.md section 2). Every ray of the camera
// passes through the port's axis (the normal through the centre of projection), so the system is
// an axial camera. All indices are RELATIVE TO AIR (see media.h). Camera frame, metres.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "aquatof/core/housing.h"
#include "aquatof/core/media.h"
#include "aquatof/core/port_optics.h"

namespace aquatof {

enum class RayStatus : std::uint8_t {
  kOk = 0,
  kBlockedByFrame = 1,           // outside the port window: the ray hits the housing frame
  kTotalInternalReflection = 2,  // guard; cannot happen for a camera in air behind the layers
  kMissesPort = 3,               // travels away from (or parallel to) the port
  kPointNotBeyondPort = 4,       // Connect(): the target is not in the outside medium
};
const char* ToString(RayStatus status);

// Unpolarised Fresnel power transmittance of a dielectric interface, 1 - (Rs + Rp) / 2.
double FresnelTransmittance(double n1, double n2, double cos_i, double cos_t);

class FlatPort {
 public:
  // The housing's layers; !housing.present is a bare sensor (the outside medium starts at the
  // centre of projection). Throws InputError (Housing::Check) for a value out of range.
  explicit FlatPort(const Housing& housing);
  // A bare sensor: no housing, the outside medium starts at the centre of projection.
  static FlatPort Bare(const MediumOptics& outside);

  const Housing& options() const { return options_; }        // the housing it was built from
  const Eigen::Vector3d& normal() const { return normal_; }  // unit, pointing away from camera
  const MediumOptics& outside() const { return options_.outside; }
  bool bare() const { return bare_; }
  // The port as port_optics.h's templates take it (from the centre of projection).
  const PortFrameT<double>& frame() const { return frame_; }
  const PortLayersT<double>& layers() const { return layers_; }
  const PortWindowT<double>& window() const { return window_; }

  // A ray traced from a point in the air behind the port to the outer face.
  struct Trace {
    RayStatus status = RayStatus::kMissesPort;
    Eigen::Vector3d exit_point = Eigen::Vector3d::Zero();     // on the outer face
    Eigen::Vector3d direction_out = Eigen::Vector3d::Zero();  // unit, in the outside medium
    double group_path_to_exit_m = 0;  // one-way group optical path origin -> exit_point
    double cos_air = 1, cos_port = 1, cos_out = 1;  // direction cosines to the port normal
    double transmittance = 1;                       // one-way Fresnel transmittance of both faces
    double axial_air_m = 0;  // air distance from the origin to the inner face, along normal
  };

  // Trace from the centre of projection (origin of the camera frame); applies the window.
  Trace TraceFromCamera(const Eigen::Vector3d& dir_air) const {
    return TraceFrom(Eigen::Vector3d::Zero(), dir_air, true);
  }
  // Trace from any point in the air behind the inner face (e.g. an emitter beside the lens).
  // Without `fresnel`, transmittance is left at 1 (callers that take it per pixel save the cost).
  Trace TraceFrom(const Eigen::Vector3d& origin_air, const Eigen::Vector3d& dir_air,
                  bool apply_window, bool fresnel = true) const;

  // The exact inverse along a traced ray: the point whose one-way group path is path_m.
  Eigen::Vector3d PointAtPath(const Trace& trace, double path_m) const;
  // One-way group path of a geometric length in the outside medium.
  double OutsidePath(double outside_length_m) const {
    return options_.outside.n_group * outside_length_m;
  }
  // One-way group path to the point at geometric distance outside_length_m past the exit point.
  double PathAtOutsideLength(const Trace& trace, double outside_length_m) const {
    return trace.group_path_to_exit_m + OutsidePath(outside_length_m);
  }

  // Forward projection: the air ray from origin_air that reaches point (in the outside medium),
  // found by Newton's method on the sine of the air angle in the plane of refraction.
  struct Connection {
    RayStatus status = RayStatus::kPointNotBeyondPort;
    Eigen::Vector3d dir_air = Eigen::Vector3d::UnitZ();
    Eigen::Vector2d xu = Eigen::Vector2d::Zero();  // dir_air's x / z and y / z (valid if z > 0)
    Trace trace;
    double outside_length_m = 0;  // geometric length from the exit point to the target
    double group_path_m = 0;      // one-way group path origin -> target
  };
  // (port_optics.h: PortAxialPoint, SolveAirSine, AirRayToPoint, then TraceFrom.)
  Connection Connect(const Eigen::Vector3d& origin_air, const Eigen::Vector3d& point,
                     bool apply_window) const;

  // Beam spreading dA_perp / dOmega_air (m^2 per steradian of air-side solid angle) at geometric
  // distance s past the exit point, for a point source at the trace's origin: the generalised
  // r^2 of the inverse-square law (s^2 for a bare sensor in air). Derived in the meridional and
  // sagittal planes of the axial system: J = (h / sin th_a) * (dP/dth_a . perp).
  double Spreading(const Trace& trace, double outside_length_m) const;
  // Its two factors: lateral displacement at the point per radian of air angle in the sagittal
  // (h / sin(th_a)) and the meridional (dP/dth_a . perp) direction; Spreading is their product.
  void SpreadingFactors(const Trace& trace, double outside_length_m, double* sagittal_m,
                        double* meridional_m) const;

 private:
  void InitOptics();

  Housing options_;
  Eigen::Vector3d normal_;
  Eigen::Vector3d window_x_, window_y_;
  bool bare_ = false;
  PortFrameT<double> frame_;
  PortLayersT<double> layers_;
  PortWindowT<double> window_;
};

}  // namespace aquatof
