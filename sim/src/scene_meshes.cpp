#include "aquatof/sim/scene_meshes.h"

#include "aquatof/core/error.h"
#include "aquatof/sim/builtin_assets.h"
#include "aquatof/sim/gltf_loader.h"

namespace aquatof {

namespace {
constexpr float kDefaultAlbedo = 0.5f;
}

std::vector<TriangleMesh> LoadSceneMeshes(const Scene& scene) {
  std::vector<TriangleMesh> meshes;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectDescription& o = scene.objects[i];
    const std::string key = "objects." + std::to_string(i) + ".asset";
    TriangleMesh mesh;
    try {
      if (o.asset.rfind("builtin:", 0) == 0) {
        mesh = MakeBuiltinAsset(o.asset.substr(8));
      } else {
        std::filesystem::path path = o.asset;
        if (path.is_relative()) path = scene.directory / path;
        mesh = LoadGltf(path, scene.directory, kDefaultAlbedo);
        if (o.frame == AssetFrame::kGltf) {
          const Eigen::Matrix3d object_from_gltf = ObjectFromGltf();
          for (Eigen::Vector3d& v : mesh.vertices) v = object_from_gltf * v;
        }
      }
    } catch (const InputError& e) {
      throw InputError(o.where, 0, key, e.what());
    }
    if (o.nir_albedo) mesh.SetUniformAlbedo(static_cast<float>(*o.nir_albedo));
    if (o.base_colour) mesh.SetUniformColour(o.base_colour->cast<float>());
    mesh.Transform(o.world_from_object);
    mesh.Check(o.asset);
    meshes.push_back(std::move(mesh));
  }
  return meshes;
}

}  // namespace aquatof
