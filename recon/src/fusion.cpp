#include "aquatof/recon/fusion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "aquatof/core/error.h"

namespace aquatof {
namespace {
double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

void FusionOptions::Check() const {
  tsdf.Check();
  bilateral.Check();
  pyramid.Check();
  icp.Check();
  if (icp.levels > pyramid.levels)
    throw InputError("", 0, "icp.levels", "must not exceed pyramid.levels");
  if (raycast_level < 0 || raycast_level >= pyramid.levels)
    throw InputError(
        "", 0, "fusion.raycast_level",
        "is " + std::to_string(raycast_level) + ", must be in [0, pyramid.levels - 1]");
  if (!(volume_centre_distance_m >= 0))
    throw InputError("", 0, "fusion.volume_centre_distance_m", "must be >= 0 (0 = auto)");
}

KinectFusion::KinectFusion(const ProjectiveModel& model, const FusionOptions& options,
                           const Rigid3& world_from_first_camera)
    : model_(model),
      options_(options),
      pyramid_(model, options.pyramid.levels),
      pose_(world_from_first_camera) {
  options_.Check();
}

void KinectFusion::Place(const RayDistanceImage& first) {
  double centre = options_.volume_centre_distance_m;
  if (!(centre > 0)) {
    std::vector<float> valid;
    for (float d : first.distance)
      if (IsValidDistance(d)) valid.push_back(d);
    if (valid.empty()) {
      centre = 0.5;
    } else {
      std::nth_element(valid.begin(), valid.begin() + static_cast<long>(valid.size() / 2),
                       valid.end());
      centre = static_cast<double>(valid[valid.size() / 2]);
    }
  }
  TsdfOptions t = options_.tsdf;
  const double side = t.resolution / t.voxels_per_m;
  const Eigen::Vector3d c = pose_ * Eigen::Vector3d(0, 0, centre);
  t.origin_m = c - Eigen::Vector3d::Constant(0.5 * side);
  volume_ = std::make_unique<TsdfVolume>(t);
}

FrameStats KinectFusion::ProcessFrame(const RayDistanceImage& frame, int index,
                                      const std::optional<Rigid3>& known_pose) {
  if (frame.width != model_.width() || frame.height != model_.height())
    throw InputError("", 0, "", "frame size does not match the camera model");
  FrameStats s;
  s.index = index;
  if (!volume_) Place(frame);

  if (!options_.track) {
    if (!known_pose)
      throw InputError("", 0, "fusion.track", "tracking is off but the frame has no pose");
    pose_ = *known_pose;
  } else if (has_model_) {
    auto t0 = std::chrono::steady_clock::now();
    const RayDistanceImage filtered =
        options_.bilateral_filter ? BilateralFilter(frame, options_.bilateral) : frame;
    s.ms_bilateral = Ms(t0);
    t0 = std::chrono::steady_clock::now();
    const std::vector<VertexNormalMap> maps =
        pyramid_.ComputeVertexNormals(filtered, options_.pyramid);
    s.ms_pyramid = Ms(t0);
    t0 = std::chrono::steady_clock::now();
    const IcpResult r = TrackFrameToModel(pyramid_.level(options_.raycast_level), maps,
                                          model_world_, pose_, pose_, options_.icp);
    s.ms_track = Ms(t0);
    s.icp_rms_m = r.rms_residual_m;
    s.icp_inliers = r.inliers;
    s.icp_inlier_fraction = r.inlier_fraction;
    s.icp_iterations = r.iterations;
    if (r.lost) {
      s.lost = true;
      s.reset = true;
      s.reason = r.reason;
      events_.push_back({index, "tracking lost (" + r.reason + "); volume reset at the last pose"});
      volume_->Reset();
      has_model_ = false;
    } else {
      s.tracked = true;
      pose_ = r.world_from_camera;
    }
  }
  s.world_from_camera = pose_;

  auto t0 = std::chrono::steady_clock::now();
  volume_->Integrate(model_, frame.distance, pose_);
  s.ms_integrate = Ms(t0);
  if (options_.track) {
    t0 = std::chrono::steady_clock::now();
    const TsdfVolume::RaycastResult ray =
        volume_->Raycast(pyramid_.level(options_.raycast_level), pose_);
    s.ms_raycast = Ms(t0);
    model_world_.width = ray.width;
    model_world_.height = ray.height;
    model_world_.vertices = ray.points;
    model_world_.normals = ray.normals;
    has_model_ = true;
  }
  return s;
}

}  // namespace aquatof
