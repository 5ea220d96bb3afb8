#pragma once
// Batched float projection for fusion's inner loops (TSDF integration: every voxel of the
// touched blocks; ICP: every frame vertex at every iteration): 8 camera-frame points at a time,
// laid out so that the arithmetic vectorises. Internal to recon/.
//
// Each projector evaluates its model's Project() (projective_model.h) in float:
//  - PinholeProjector: PinholeModel::Project (DistortNormalized, the same image bounds);
//  - RefractiveProjector: RefractiveModel::Project: the same table over the housing's axial
//    symmetry (in float), one Newton step of the air-angle equation in float (the double path
//    takes one in double), the same window, direction, distortion and bounds;
//  - LevelProjector: a pyramid level (DownsampledModel::Project) over one of the above;
//  - ModelProjector: any other model through the virtual Project(), point by point.
// Float moves a projection by ~1e-4 pixels and a distance by ~1e-7 m, which changes the nearest
// pixel only for points within that of a pixel boundary; tests compare each fast path with the
// model's Project(). Everything here is a pure function of its inputs: no thread dependence.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <vector>

#include "aquatof/core/camera.h"
#include "aquatof/recon/depth_maps.h"
#include "aquatof/recon/projective_model.h"
#include "aquatof/recon/refractive_model.h"

namespace aquatof {
namespace fusion_detail {

constexpr int kLanes = 8;
using Lane = Eigen::Array<float, kLanes, 1>;

struct Projection8 {
  float u[kLanes], v[kLanes], distance[kLanes];
  bool ok[kLanes];
};

// Brown-Conrady distortion of normalised coordinates, term by term as DistortNormalized.
struct Distortion {
  float fx, fy, cx, cy, u_end, v_end, k1, k2, k3, p1, p2;
  explicit Distortion(const Intrinsics& k)
      : fx(static_cast<float>(k.fx_px)),
        fy(static_cast<float>(k.fy_px)),
        cx(static_cast<float>(k.cx_px)),
        cy(static_cast<float>(k.cy_px)),
        u_end(static_cast<float>(k.width_px) - 0.5f),
        v_end(static_cast<float>(k.height_px) - 0.5f),
        k1(static_cast<float>(k.k1)),
        k2(static_cast<float>(k.k2)),
        k3(static_cast<float>(k.k3)),
        p1(static_cast<float>(k.p1)),
        p2(static_cast<float>(k.p2)) {}
  // Pixel position of normalised (x, y); in_image: within [-0.5, size - 0.5).
  void Pixel(const Lane& x, const Lane& y, Lane* pu, Lane* pv) const {
    const Lane r2 = x * x + y * y;
    const Lane radial = 1.0f + r2 * (k1 + r2 * (k2 + r2 * k3));
    const Lane xd = x * radial + (2.0f * p1) * x * y + p2 * (r2 + 2.0f * x * x);
    const Lane yd = y * radial + p1 * (r2 + 2.0f * y * y) + (2.0f * p2) * x * y;
    *pu = fx * xd + cx;
    *pv = fy * yd + cy;
  }
  bool InImage(float pu, float pv) const {
    return pu >= -0.5f && pu < u_end && pv >= -0.5f && pv < v_end;
  }
};

class PinholeProjector {
 public:
  explicit PinholeProjector(const Intrinsics& k) : distortion_(k) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection8* out) const {
    const Lane inv_z = pz.inverse();
    Lane pu, pv;
    distortion_.Pixel(px * inv_z, py * inv_z, &pu, &pv);
    const Lane distance = (px * px + py * py + pz * pz).sqrt();
    for (int k = 0; k < kLanes; ++k) {
      out->ok[k] = pz[k] > 1e-6f && distortion_.InImage(pu[k], pv[k]);
      out->u[k] = pu[k];
      out->v[k] = pv[k];
      out->distance[k] = distance[k];
    }
  }

 private:
  Distortion distortion_;
};

class RefractiveProjector {
 public:
  explicit RefractiveProjector(const RefractiveModel& model);
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection8* out) const;

 private:
  Distortion distortion_;
  bool tilted_ = false;
  float r_[3][3] = {};  // camera_from_port
  float gap_ = 0, thickness_ = 0, gt_ = 0, n_port2_ = 1, n_out2_ = 1, s_max_ = 1;
  float half_window_w_ = 0, half_window_h_ = 0;  // 0 = unlimited
  int nx_ = 0, nq_ = 0;
  const float* q_max_ = nullptr;  // the model's table, rounded to float
  const float* sine_ = nullptr;
};

class ModelProjector {
 public:
  explicit ModelProjector(const ProjectiveModel& model) : model_(&model) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection8* out) const {
    for (int k = 0; k < kLanes; ++k)
      out->ok[k] = model_->Project(Eigen::Vector3f(px[k], py[k], pz[k]), &out->u[k], &out->v[k],
                                   &out->distance[k]);
  }

 private:
  const ProjectiveModel* model_;
};

// A pyramid level's camera (DownsampledModel::Project): the base model's projection, rescaled
// (a power of two: exact in float), within the level's image.
template <typename Base>
class LevelProjector {
 public:
  LevelProjector(const Base& base, const DownsampledModel& level)
      : base_(base),
        scale_(static_cast<float>(1 << level.level())),
        u_end_(static_cast<float>(level.width()) - 0.5f),
        v_end_(static_cast<float>(level.height()) - 0.5f) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection8* out) const {
    base_.Project(px, py, pz, out);
    for (int k = 0; k < kLanes; ++k) {
      const float lu = (out->u[k] + 0.5f) / scale_ - 0.5f, lv = (out->v[k] + 0.5f) / scale_ - 0.5f;
      out->ok[k] = out->ok[k] && lu >= -0.5f && lu < u_end_ && lv >= -0.5f && lv < v_end_;
      out->u[k] = lu;
      out->v[k] = lv;
    }
  }

 private:
  Base base_;
  float scale_, u_end_, v_end_;
};

// Calls f(projector) with the fastest projector for a model that is not a pyramid level.
template <typename F>
void WithBaseProjector(const ProjectiveModel& model, F&& f) {
  if (const auto* pinhole = dynamic_cast<const PinholeModel*>(&model)) {
    f(PinholeProjector(pinhole->intrinsics()));
  } else if (const auto* refractive = dynamic_cast<const RefractiveModel*>(&model)) {
    f(RefractiveProjector(*refractive));
  } else {
    f(ModelProjector(model));
  }
}

// Calls f(projector) with the fastest projector for the model's dynamic type.
template <typename F>
void WithProjector(const ProjectiveModel& model, F&& f) {
  if (const auto* level = dynamic_cast<const DownsampledModel*>(&model)) {
    WithBaseProjector(level->base(), [&](const auto& base) {
      f(LevelProjector<std::decay_t<decltype(base)>>(base, *level));
    });
  } else {
    WithBaseProjector(model, f);
  }
}

}  // namespace fusion_detail
}  // namespace aquatof
