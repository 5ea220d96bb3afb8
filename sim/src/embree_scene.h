#pragma once
// The scene's meshes as one Embree scene, built the same way for the depth renderer and the
// colour renderer.
#include <embree3/rtcore.h>

#include <cstddef>
#include <functional>
#include <vector>

#include "aquatof/core/mesh.h"
#include "embree_errors.h"

namespace aquatof::embree {

// Above this many triangles the BVH is built compact (embree_scene.cpp says why).
inline constexpr std::size_t kCompactBvhTriangles = 2'000'000;

// A committed scene of one triangle geometry per non-empty mesh (float copies of its vertices).
// `attached(geometry_id, mesh)` is called for each, for the caller's per-geometry materials.
// Throws RuntimeError with the device's first error (`errors`, its error callback's record) if
// Embree reports one; the scene is then released.
RTCScene BuildTriangleScene(RTCDevice device, DeviceErrors& errors,
                            const std::vector<TriangleMesh>& meshes,
                            const std::function<void(unsigned, const TriangleMesh&)>& attached);

}  // namespace aquatof::embree
