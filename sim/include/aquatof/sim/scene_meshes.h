#pragma once
// The scene's objects as triangle meshes in the world frame.
#include <vector>

#include "aquatof/core/mesh.h"
#include "aquatof/sim/scene.h"

namespace aquatof {

// One mesh per object: the asset (builtin:NAME, or a glTF file relative to the scene's directory
// whose buffers lie in its own directory tree or the scene's, turned by ObjectFromGltf() unless
// the object's frame is camera), its albedo overridden when the object gives nir_albedo, placed
// by world_from_object. Throws InputError naming the object's entry.
std::vector<TriangleMesh> LoadSceneMeshes(const Scene& scene);

}  // namespace aquatof
