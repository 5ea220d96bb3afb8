#pragma once
// Small helpers shared by the simulator tests: a renderer built from scene text.
#include <memory>
#include <string>
#include <vector>

#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"

namespace aquatof::testing {

struct SceneRenderer {
  Scene scene;
  std::unique_ptr<Renderer> renderer;
};

inline SceneRenderer MakeRenderer(const std::string& yaml,
                                  const std::vector<std::string>& overrides,
                                  const RenderSettings& settings) {
  SceneRenderer out;
  out.scene = ParseScene(yaml, "test-scene.yaml", ".", overrides);
  out.renderer = std::make_unique<Renderer>(out.scene, LoadSceneMeshes(out.scene), settings);
  return out;
}

inline RenderSettings Roi(int u0, int v0, int w, int h, bool ideal = false) {
  RenderSettings s;
  s.ideal = ideal;
  s.roi_u0 = u0;
  s.roi_v0 = v0;
  s.roi_width = w;
  s.roi_height = h;
  return s;
}

// A wall facing the camera (the exactly planar pool wall) at distance z under water, behind the
// default housing, with the given NIR albedo.
inline std::string WallScene(double z_m, double albedo, const std::string& medium = "water",
                             bool housing = true) {
  return std::string("format: aquatof-scene/1\n") +
         (housing ? "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
                  : "") +
         "medium: {kind: " + medium + "}\n" +
         "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, " +
         std::to_string(z_m) + "]}\n    nir_albedo: " + std::to_string(albedo) + "\n";
}

}  // namespace aquatof::testing
