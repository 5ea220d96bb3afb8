// Where single scattering stops being enough (docs/physics.md section 5, "Multiple
// scattering"): over E6's turbidities and wall distances, the Monte-Carlo backscatter of every
// scattering order (tests/common/volume_mc.h) against its single-scattering part, and what the
// missing orders would do to the reported depth of a wall (the renderer's noiseless raw
// correlations of the wall, with and without the multiply scattered phasor added, decoded).
// Not a test: `cmake --build build --target backscatter_study && build/tests/backscatter_study`
// (about 4 minutes on 2 cores); prints Markdown tables. `backscatter_study PATHS`: the centre pixel
// only, the wall at 0.5 m, with PATHS paths (1000000: about 5 minutes).
#include <tbb/global_control.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"
#include "common/volume_mc.h"

namespace aquatof {
namespace {

std::string WallScene(double z_m, double b) {
  return "format: aquatof-scene/1\n"
         "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
         "medium: {kind: water, scattering_per_m: " +
         std::to_string(b) +
         "}\n"
         "objects:\n  - asset: builtin:pool_wall\n    pose: {translation_m: [0, 0, " +
         std::to_string(z_m) +
         "]}\n    nir_albedo: 0.55\n"
         "render: {noise: false, multipath: false}\n";
}

// The pixel's total phasor at frequency f from the renderer's noiseless raw samples (electrons,
// I + iQ = 1.5 contrast P: core/tof.h).
Phasor RenderedPhasor(const RenderedFrame& frame, int u, int v, int f, double gain) {
  double m[3];
  for (int k = 0; k < kNumPhaseSteps; ++k)
    m[k] = static_cast<double>(frame.raw[static_cast<std::size_t>(f * 3 + k)][frame.index(u, v)]) *
           gain;
  return {m[0] - 0.5 * (m[1] + m[2]), -std::sqrt(0.75) * (m[1] - m[2])};
}

void Study(double forward_g, const std::vector<double>& bs, const std::vector<double>& walls,
           std::uint64_t paths, bool centre_only = false) {
  const std::vector<std::array<int, 2>> pixels =
      centre_only ? std::vector<std::array<int, 2>>{{256, 208}}
                  : std::vector<std::array<int, 2>>{{96, 208}, {256, 208}, {416, 208}};
  std::printf(
      "\nforward_g %.2f, %llu paths per pixel\n\n"
      "| b (1/m) | wall (m) | pixel | single-scattering DC (e-) | multiple / single, DC | multiple "
      "/ "
      "single, 80 / 16 / 120 MHz | wall return / single | path change at 80 / 16 / 120 MHz (mm) "
      "|\n|---|---|---|---|---|---|---|---|\n",
      forward_g, static_cast<unsigned long long>(paths));
  for (const double b : bs) {
    for (const double d : walls) {
      const Scene scene = ParseScene(WallScene(d, b), "study.yaml", ".", {});
      RenderSettings settings;
      settings.raw = true;
      settings.roi_u0 = 90;
      settings.roi_v0 = 200;
      settings.roi_width = 340;
      settings.roi_height = 16;
      const Renderer renderer(scene, LoadSceneMeshes(scene), settings);
      const RenderedFrame frame = renderer.Render(0, Rigid3{});
      const testing::VolumeMc mc(renderer.camera(), scene.sensor.radiometry, renderer.modulation());
      testing::VolumeMcOptions o;
      o.max_order = 12;
      o.paths = paths;
      o.stop_plane_m = d;
      o.forward_g = forward_g;
      const double gain = scene.sensor.noise.gain_e_per_dn;
      const double contrast = scene.sensor.noise.modulation_contrast;
      for (const auto& p : pixels) {
        const testing::VolumeMcEstimate e = mc.Pixel(p[0], p[1], o);
        double ratio[kNumFrequencies], dl[kNumFrequencies], wall = 0;
        for (int f = 0; f < kNumFrequencies; ++f) {
          const Phasor single = e.first.phasor(f);
          const Phasor extra = e.all.phasor(f) - single;
          ratio[f] = std::abs(extra) / std::abs(single);
          // The rendered pixel (wall + single scattering) with the further orders added.
          const Phasor without = RenderedPhasor(frame, p[0], p[1], f, gain);
          const Phasor with = without + 1.5 * contrast * extra;
          if (f == 0)
            wall = std::abs(without - 1.5 * contrast * single) / std::abs(1.5 * contrast * single);
          const double wrap = renderer.modulation().WrapPath_m(f);
          dl[f] = std::arg(with / without) / (2.0 * kPi) * wrap * 1e3;
        }
        std::printf(
            "| %.2f | %.2f | %d,%d | %.1f | %.3f +- %.3f | %.3f / %.3f / %.3f | %.2f | %+.2f / "
            "%+.2f / %+.2f |\n",
            b, d, p[0], p[1], e.first.dc, e.higher.dc / e.first.dc, e.higher.se_dc / e.first.dc,
            ratio[0], ratio[1], ratio[2], wall, dl[0], dl[1], dl[2]);
        std::fflush(stdout);
      }
    }
  }
}

int Main(int argc, char** argv) {
  if (argc > 1) {  // PATHS: the centre pixel only, wall at 0.5 m, with PATHS paths
    Study(0.92, {0.25, 0.5, 1.0, 2.0}, {0.5}, std::strtoull(argv[1], nullptr, 10), true);
    return 0;
  }
  Study(0.92, {0.25, 0.5, 1.0, 1.5, 2.0}, {0.4, 0.5, 0.6}, 100000);
  // The forward lobe's sensitivity (the renderer does not define it): b = 1 /m, wall at 0.5 m.
  Study(0.85, {1.0}, {0.5}, 100000);
  Study(0.97, {1.0}, {0.5}, 100000);
  return 0;
}

}  // namespace
}  // namespace aquatof

int main(int argc, char** argv) {
  return aquatof::Main(argc, argv);
}
