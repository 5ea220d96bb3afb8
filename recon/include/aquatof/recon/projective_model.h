#pragma once
// What fusion needs of a camera: the measurement ray of every pixel and where a camera-frame
// point falls in the image. Distances along rays are metric, from the ray's origin: for a
// pinhole the origin is the centre of projection (the distance is the range |p|); for the
// refractive camera in its housing it is the pixel's exit point on the port and the direction is
// the refracted ray in the water (physics.md section 2). Fusion is written against this
// interface only, so the same TSDF, raycaster and ICP run with either model.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "aquatof/core/camera.h"
#include "aquatof/core/port_optics.h"

namespace aquatof {

// ProjectionBatch::kSize points projected at once (ProjectiveModel::ProjectBatch): what fusion's
// inner loops (TSDF integration, ICP association) consume.
struct ProjectionBatch {
  static constexpr int kSize = 32;
  float u[kSize], v[kSize], distance[kSize];
  bool ok[kSize];
};

struct MeasurementRay {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();      // camera frame, metres
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();  // unit
  bool valid = false;
};

class ProjectiveModel {
 public:
  virtual ~ProjectiveModel() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  // The measurement ray of integer pixel (u, v) (pixel centre).
  virtual const MeasurementRay& Ray(int u, int v) const = 0;
  // A camera-frame point: the continuous pixel position (integer = pixel centre) of the ray
  // through it and its distance along that ray from the ray's origin. False if the point is
  // behind the camera, inside the housing, or outside the image.
  virtual bool Project(const Eigen::Vector3f& p, float* u, float* v, float* distance) const = 0;
  // Project() of the points (px[k], py[k], pz[k]), k < ProjectionBatch::kSize. The models here
  // override it with their projection evaluated in float, vectorised (recon/src/projectors.h:
  // within ~1e-4 px and ~1e-7 m of Project()); this default calls Project() point by point.
  virtual void ProjectBatch(const float* px, const float* py, const float* pz,
                            ProjectionBatch* out) const;
};

// Pinhole with Brown-Conrady distortion (what the thesis's pipeline and Kinect Fusion assume).
// Rays start at the centre of projection.
class PinholeModel final : public ProjectiveModel {
 public:
  explicit PinholeModel(const Intrinsics& intrinsics);
  int width() const override { return intrinsics_.width_px; }
  int height() const override { return intrinsics_.height_px; }
  const MeasurementRay& Ray(int u, int v) const override {
    return rays_[static_cast<std::size_t>(v) * intrinsics_.width_px + u];
  }
  bool Project(const Eigen::Vector3f& p, float* u, float* v, float* distance) const override;
  void ProjectBatch(const float* px, const float* py, const float* pz,
                    ProjectionBatch* out) const override;
  const Intrinsics& intrinsics() const { return intrinsics_; }
  // The lens and image as the projection templates take them (core/port_optics.h), in double
  // (Project) and rounded to float (ProjectBatch).
  const CameraOpticsT<double>& optics() const { return optics_; }
  const CameraOpticsT<float>& float_optics() const { return float_optics_; }

 private:
  Intrinsics intrinsics_;
  CameraOpticsT<double> optics_;
  CameraOpticsT<float> float_optics_;
  std::vector<MeasurementRay> rays_;
};

}  // namespace aquatof
