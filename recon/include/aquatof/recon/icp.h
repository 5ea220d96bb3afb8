#pragma once
// Camera tracking for fusion: frame-to-model projective point-to-plane ICP (Newcombe et al.
// 2011, section 3.5; the linearisation of Low 2004), coarse to fine over a pyramid, with a
// status for the expected numerical failure, lost tracking (conventions.md section 6).
#include <array>
#include <string>
#include <vector>

#include "aquatof/core/rigid.h"
#include "aquatof/recon/depth_maps.h"
#include "aquatof/recon/projective_model.h"

namespace aquatof {

struct IcpOptions {
  int levels = 3;                             // pyramid levels used, [1, 3]
  std::array<int, 3> iterations = {2, 4, 8};  // per level, finest first (KinectFusion); [0, 100]
  double max_distance_m = 0.05;  // correspondence rejection: |p_world - model point|, metres
  // Correspondence rejection: angle between the frame's and the model's normals, degrees. 45, not
  // KinectFusion's 20: under water (depth noise ~8 mm at 0.5 m) per-pixel normals scatter so
  // widely that 20 (and 30) rejected almost every correspondence and tracking was lost (a dark
  // house at 0.55 m: every frame; the pool wall after 22 frames), while 35-60 tracked with the
  // same accuracy; in air 45 tracks as well as 20 (recon/README.md, "Tracking under water").
  double max_angle_deg = 45.0;
  double min_inlier_fraction = 0.1;  // inliers / valid frame vertices below this: lost; [0, 1]
  double max_residual_m = 0.02;      // RMS point-to-plane residual above this: lost, metres
  double max_motion_m = 0.10;        // |translation| of initial^-1 * result above this: lost
  double max_rotation_deg = 15.0;    // rotation angle of initial^-1 * result above this: lost
  // Above this the final step's 6x6 system (rotation scaled by the points' RMS radius about their
  // centroid, so that it is dimensionless) is degenerate: lost. The tests' corner of three walls is
  // ~8, a single plane is infinite (three unconstrained directions).
  double max_condition_number = 1e4;
  // A level stops early when an increment is below this (|dt| + angle x RMS lever arm, metres,
  // >= 0); `converged` reports whether the last increment at the finest level was.
  double convergence_m = 1e-6;
  // Throws InputError naming "icp.<field>" with its value and allowed range.
  void Check() const;
};

struct IcpResult {
  bool converged = false;  // the last increment was below convergence_m
  bool lost = false;       // tracking lost; `reason` says why and world_from_camera = initial
  Rigid3 world_from_camera;
  double rms_residual_m = 0;    // RMS point-to-plane residual of the inliers, finest level used
  int inliers = 0;              // of the finest level used, at the last iteration
  double inlier_fraction = 0;   // inliers / valid frame vertices (vertex and normal) at that level
  int iterations = 0;           // Gauss-Newton steps over all levels
  double condition_number = 0;  // of the last (dimensionless) system solved
  std::string reason;           // empty unless lost
};

// Frame-to-model projective point-to-plane ICP. `frame_pyramid`: the current frame's vertex
// and normal maps in its camera frame, finest first (at least options.levels; level 0 at the
// model's resolution). `model_world`: the raycast of the model at the resolution of `model`,
// world-frame points and normals (NaN where empty), rendered from `model_pose`
// (world_from_camera of the raycast). `initial`: first guess of the current world_from_camera,
// usually the previous pose.
//
// Association: a frame vertex v -> p = T v (world) -> q = model_pose^-1 p -> model.Project(q)
// -> nearest pixel -> model point m, normal n; rejected beyond max_distance_m or max_angle_deg.
// Each step minimises sum (n . (T' v - m))^2 linearised about the centroid of the frame; the
// 6x6 normal equations are accumulated in double per image row and the rows summed in row
// order, so the result does not depend on the thread count (TBB). A step whose system is
// ill-conditioned (a wall can drop out of the inliers for a step or two) moves only along the
// well-constrained directions, pivoting about the camera centre. Lost (a status, not an
// exception; world_from_camera is then `initial`) when a level has no valid vertices, a step
// has fewer than 6 inliers or an inlier fraction below min_inlier_fraction, the final system is
// degenerate, or the final residual or the motion from `initial` is out of bounds.
// Throws InputError on bad options or a pyramid that does not fit the model.
IcpResult TrackFrameToModel(const ProjectiveModel& model,
                            const std::vector<VertexNormalMap>& frame_pyramid,
                            const VertexNormalMap& model_world, const Rigid3& model_pose,
                            const Rigid3& initial, const IcpOptions& options);

}  // namespace aquatof
