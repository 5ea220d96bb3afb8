#pragma once
// The scene's objects as triangle meshes in the world frame.
#include <vector>

#include "aquatof/core/mesh.h"
#include "aquatof/sim/scene.h"

namespace aquatof {

// One mesh per object: the asset (builtin:NAME or a glTF file relative to the scene's
// directory, which must stay inside it), its albedo overridden when the object gives
// nir_albedo, placed by world_from_object. Throws InputError naming the object's entry.
std::vector<TriangleMesh> LoadSceneMeshes(const Scene& scene);

}  // namespace aquatof
