#pragma once
// The camera in its housing as fusion sees it (the `exact` pipeline): each pixel's measurement
// ray is its refracted ray in the water, starting at its exit point on the port, and a point is
// projected by the exact forward model of core/ (the ray through the port that reaches it).
// The forward projection uses the housing's axial symmetry: in the port frame a point is an
// axial and a radial distance, and the sine of the air angle of its ray is a smooth function of
// two numbers, tabulated once; one Newton step of FlatPort::SolveAirSine from the table's value
// makes it exact (to ~1e-12 in the sine, far below 1e-6 pixel).
#include <vector>

#include "aquatof/core/refractive_camera.h"
#include "aquatof/recon/projective_model.h"

namespace aquatof {
namespace fusion_detail {
struct RefractiveParams;  // recon/src/projectors.h: the same projection in float, 8 at a time
}

class RefractiveModel final : public ProjectiveModel {
 public:
  explicit RefractiveModel(const RefractiveCamera& camera);
  int width() const override { return camera_.width(); }
  int height() const override { return camera_.height(); }
  const MeasurementRay& Ray(int u, int v) const override {
    return rays_[static_cast<std::size_t>(v) * camera_.width() + u];
  }
  bool Project(const Eigen::Vector3f& p, float* u, float* v, float* distance) const override;
  const RefractiveCamera& camera() const { return camera_; }

 private:
  friend struct fusion_detail::RefractiveParams;
  double TableSine(double x, double q_norm) const;

  const RefractiveCamera& camera_;
  std::vector<MeasurementRay> rays_;
  Eigen::Matrix3d camera_from_port_;  // columns: the port frame's x, y and normal axes
  double gap_ = 0, thickness_ = 0, n_port_ = 1, n_out_ = 1;
  double s_max_ = 1;  // largest air-angle sine the image sees (plus a margin)
  // Table over x = (g + t) / (w + g + t) in [0, 1] and q_norm = (rho / w) / q_max(x) in [0, 1].
  int nx_ = 0, nq_ = 0;
  std::vector<double> q_max_;            // per x knot
  std::vector<double> sine_;             // nx_ * nq_
  std::vector<float> q_max_f_, sine_f_;  // the same, rounded to float
};

}  // namespace aquatof
