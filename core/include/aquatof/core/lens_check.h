#pragma once
// Whether a Brown-Conrady lens (camera.h) is one-to-one over its image. A calibration fitted to
// corners in the middle of the image can hold a distortion that folds back before the image
// edge: two scene directions then reach one pixel, the pixels beyond the fold have no
// undistortion, and every inverse (reconstruct's, OpenCV's) fails or is ambiguous there.
#include <Eigen/Core>
#include <optional>

#include "aquatof/core/camera.h"

namespace aquatof {

// The first pixel inside the image (pixel centres at integers; the image spans [-0.5, width -
// 0.5] x [-0.5, height - 0.5]) where the distortion folds, found marching outward from the
// optical axis along 720 rays of the undistorted plane in steps of 1e-3 (normalised): the
// Jacobian of DistortT stops being positive definite in orientation (determinant <= 0), or a ray
// has not left the image at a normalised radius of 5. nullopt: one-to-one over the image.
std::optional<Eigen::Vector2d> LensFoldInImage(const Intrinsics& k);

}  // namespace aquatof
