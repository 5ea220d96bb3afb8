#pragma once
// Camera trajectories of a scene (scenes/README.md, "camera"): the world_from_camera pose and
// timestamp of every frame.
#include <vector>

#include "aquatof/core/rigid.h"
#include "aquatof/sim/scene.h"

namespace aquatof {

struct TimedPose {
  double timestamp_s = 0;
  Rigid3 world_from_camera;
};

// Poses for `frames` frames. `seed` seeds the handheld walk when the scene gives no seed of its
// own. File trajectories are read here (TUM lines "t tx ty tz qx qy qz qw", '#' comments);
// a bad line throws InputError naming the file and line.
std::vector<TimedPose> MakeTrajectory(const CameraDescription& camera, int frames,
                                      std::uint64_t seed);

// Reads every pose of a TUM trajectory file.
std::vector<TimedPose> ReadTumTrajectory(const std::filesystem::path& path);
// One TUM line for a pose (quaternion order qx qy qz qw, as the TUM format defines).
std::string FormatTumLine(const TimedPose& pose);

}  // namespace aquatof
