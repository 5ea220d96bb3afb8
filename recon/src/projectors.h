#pragma once
// Batched float projection for fusion's inner loops (TSDF integration: every voxel of the
// touched blocks; ICP: every frame vertex at every iteration): 32 camera-frame points at a time,
// laid out so that the arithmetic vectorises and independent registers (2 to 8 by instruction set)
// hide each other's latency; and TSDF integration's voxel update on the same lanes. Internal to
// recon/.
//
// Each projector evaluates its model's Project() (projective_model.h) in float, with exactly
// rounded IEEE operations (no approximate square roots), vectorised with SSE2, AVX2 or AVX-512
// (the same bits: projector_kernels.inc):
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
#include <cstdint>
#include <type_traits>
#include <vector>

#include "aquatof/core/camera.h"
#include "aquatof/recon/depth_maps.h"
#include "aquatof/recon/projective_model.h"
#include "aquatof/recon/refractive_model.h"

namespace aquatof {
namespace fusion_detail {

constexpr int kLanes = 32;
using Lane = Eigen::Array<float, kLanes, 1>;

struct Projection {
  float u[kLanes], v[kLanes], distance[kLanes];
  bool ok[kLanes];
};

// The pinhole's constants in float (Intrinsics, DistortNormalized's coefficients).
struct PinholeParams {
  float fx, fy, cx, cy, u_end, v_end, k1, k2, k3, p1, p2;  // u_end = width - 0.5, ...
  explicit PinholeParams(const Intrinsics& k);
};

// The refractive model's constants and table in float (RefractiveModel::Project).
struct RefractiveParams {
  explicit RefractiveParams(const RefractiveModel& model);
  PinholeParams camera;
  bool tilted = false;
  float r[3][3] = {};  // camera_from_port
  float gap = 0, thickness = 0, gt = 0, n_port2 = 1, n_out2 = 1, s_max = 1;
  float half_window_w = 0, half_window_h = 0;  // 0 = unlimited
  int nx = 0, nq = 0;
  const float* q_max = nullptr;  // the model's table, rounded to float
  const float* sine = nullptr;
};

// The instruction sets the kernels are compiled for. All give the same bits.
enum class Isa { kSse2, kAvx2, kAvx512 };
const char* IsaName(Isa isa);
bool IsaSupported(Isa isa);  // by this CPU (and compiler)
Isa BestIsa();               // the widest supported: what ProjectPinhole/ProjectRefractive use

// The kernels (projectors.cpp), kLanes points each, with the best ISA.
void ProjectPinhole(const PinholeParams& k, const float* px, const float* py, const float* pz,
                    Projection* out);
void ProjectRefractive(const RefractiveParams& m, const float* px, const float* py, const float* pz,
                       Projection* out);
// The same with a chosen supported ISA (for tests and benchmarks: all must give the same bits).
void ProjectPinhole(Isa isa, const PinholeParams& k, const float* px, const float* py,
                    const float* pz, Projection* out);
void ProjectRefractive(Isa isa, const RefractiveParams& m, const float* px, const float* py,
                       const float* pz, Projection* out);

// TsdfVolume::Integrate's voxel update (tsdf.cpp), for kLanes consecutive voxels of a block.
struct VoxelUpdateParams {
  // `distances`: the frame's ray distances, row-major, image_width x image_height; truncation_m
  // in metres.
  VoxelUpdateParams(const float* distances, int image_width, int image_height, float truncation_m,
                    float weight_cap)
      : ray_distance(distances),
        width(static_cast<float>(image_width)),
        u_last(static_cast<float>(image_width - 1)),
        v_last(static_cast<float>(image_height - 1)),
        truncation(truncation_m),
        inv_truncation(1.0f / truncation_m),
        max_weight(weight_cap) {}
  const float* ray_distance;
  float width, u_last, v_last;  // image width, width - 1, height - 1
  float truncation, inv_truncation, max_weight;
};
// Updates tsdf[k], weight[k] for the lanes k where the projection is in view, its nearest pixel's
// distance d valid (0 < d < inf) and the voxel's sdf = d - distance >= -truncation: the mean with
// min(1, sdf / truncation) and the weight + 1, capped. Returns those lanes' bits (updated), and
// the bits of the lanes whose tsdf is negative afterwards (negative).
struct VoxelUpdateBits {
  std::uint64_t updated = 0, negative = 0;
};
VoxelUpdateBits UpdateVoxels(const VoxelUpdateParams& p, const Projection& projection, float* tsdf,
                             float* weight);
VoxelUpdateBits UpdateVoxels(Isa isa, const VoxelUpdateParams& p, const Projection& projection,
                             float* tsdf, float* weight);
static_assert(kLanes <= 64);

class PinholeProjector {
 public:
  explicit PinholeProjector(const Intrinsics& k) : params_(k) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection* out) const {
    ProjectPinhole(params_, px.data(), py.data(), pz.data(), out);
  }

 private:
  PinholeParams params_;
};

class RefractiveProjector {
 public:
  explicit RefractiveProjector(const RefractiveModel& model) : params_(model) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection* out) const {
    ProjectRefractive(params_, px.data(), py.data(), pz.data(), out);
  }

 private:
  RefractiveParams params_;
};

class ModelProjector {
 public:
  explicit ModelProjector(const ProjectiveModel& model) : model_(&model) {}
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection* out) const {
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
  void Project(const Lane& px, const Lane& py, const Lane& pz, Projection* out) const {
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
