// A scene file as `aquatof render` reads it before it renders: LoadScene, the trajectory (at most
// 4 frames), the meshes (builtin assets, glTF files beside the scene) and the optics. A glTF
// asset, asset/square.gltf (fuzz/corpus/gltf/square_data_uri.gltf), sits beside the scene.
#include <algorithm>

#include "aquatof/sim/render_checks.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"
#include "aquatof/sim/trajectory.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool asset_copied = [] {
    std::filesystem::create_directories(aquatof::fuzz::WorkDir() / "asset");
    std::filesystem::copy_file(
        std::filesystem::path(AQUATOF_SOURCE_DIR) / "fuzz/corpus/gltf/square_data_uri.gltf",
        aquatof::fuzz::WorkDir() / "asset/square.gltf");
    return true;
  }();
  (void)asset_copied;
  const std::filesystem::path file = aquatof::fuzz::WriteInput("scene.yaml", data, size);
  aquatof::fuzz::ExpectOnlyInputError([&] {
    const aquatof::Scene scene = aquatof::LoadScene(file, {});
    const int frames = std::clamp(scene.camera.frames, 1, 4);
    const std::vector<aquatof::TimedPose> poses =
        aquatof::MakeTrajectory(scene.camera, frames, scene.render.seed);
    const std::vector<aquatof::TriangleMesh> meshes = aquatof::LoadSceneMeshes(scene);
    aquatof::ResolveOptics(scene);
    aquatof::SceneWarnings(scene, meshes, poses);
  });
  return 0;
}
