// Simulator throughput, measured against raw Embree primary-ray throughput in the same run.
//
//   build/bench/sim_bench
//
// Prints, per configuration: frames/s for 512 x 424, nanoseconds per sample (wall clock, all
// cores), and the ratio of that to the raw cost of one Embree primary ray traced the same way
// (rtcIntersect1, both cores, the same scene, one ray per pixel of the same image), measured
// first in the same run: sample_over_raw_ray = (cost of a sample) / (cost of a raw ray) and
// physics_over_raw_ray = that minus one. Targets: --ideal >= 30 frames/s; the physics
// costs at most 2x the raw ray per sample. Use --benchmark_repetitions=3 on a shared machine.
// The colour camera: depth + registered colour frames/s at the defaults (target >= 4), the
// colour's own cost per pixel and its ratio to the raw ray (--benchmark_filter='Raw|Colour').
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>

#include "aquatof/sim/colour_renderer.h"
#include "aquatof/sim/renderer.h"
#include "aquatof/sim/scene.h"
#include "aquatof/sim/scene_meshes.h"

namespace aquatof {
namespace {

const char* kScene = R"(format: aquatof-scene/1
housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}
medium: {kind: water}
objects:
  - asset: builtin:pool_wall
    pose: {translation_m: [0, 0, 0.5]}
)";

// A concave corner (two walls meeting 0.6 m away, under water): the multipath's cost where its
// rays hit something (on kScene's single wall every multipath ray misses).
const char* kCornerScene = R"(format: aquatof-scene/1
housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}
medium: {kind: water}
objects:
  - asset: builtin:pool_wall
    pose: {translation_m: [-1.35, 0, 0.6]}
  - asset: builtin:pool_wall
    pose: {translation_m: [0.15, 0, -0.9], rotation_deg: [0, -90, 0]}
)";

double g_raw_ns_per_ray = 0;

void BM_RawEmbreePrimaryRays(benchmark::State& state) {
  const Scene scene = ParseScene(kScene, "bench", ".", {});
  const std::vector<TriangleMesh> meshes = LoadSceneMeshes(scene);
  RTCDevice device = rtcNewDevice(nullptr);
  RTCScene rtc = rtcNewScene(device);
  rtcSetSceneBuildQuality(rtc, RTC_BUILD_QUALITY_HIGH);
  for (const TriangleMesh& m : meshes) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, m.vertices.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, m.triangles.size()));
    for (std::size_t k = 0; k < m.vertices.size(); ++k)
      for (int c = 0; c < 3; ++c) vb[3 * k + c] = static_cast<float>(m.vertices[k][c]);
    for (std::size_t k = 0; k < m.triangles.size(); ++k)
      for (int c = 0; c < 3; ++c) ib[3 * k + c] = static_cast<unsigned>(m.triangles[k][c]);
    rtcCommitGeometry(g);
    rtcAttachGeometry(rtc, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(rtc);
  const Intrinsics k = scene.sensor.intrinsics;
  std::vector<float> t_hit(static_cast<std::size_t>(k.width_px) * k.height_px);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    tbb::parallel_for(0, k.height_px, [&](int v) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (int u = 0; u < k.width_px; ++u) {
        const float x = static_cast<float>((u - k.cx_px) / k.fx_px);
        const float y = static_cast<float>((v - k.cy_px) / k.fy_px);
        const float inv = 1.0f / std::sqrt(x * x + y * y + 1.0f);
        RTCRayHit rh;
        rh.ray.org_x = rh.ray.org_y = rh.ray.org_z = 0.0f;
        rh.ray.dir_x = x * inv;
        rh.ray.dir_y = y * inv;
        rh.ray.dir_z = inv;
        rh.ray.tnear = 0;
        rh.ray.tfar = 50.0f;
        rh.ray.time = 0;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(rtc, &ctx, &rh);
        t_hit[static_cast<std::size_t>(v) * k.width_px + u] = rh.ray.tfar;
      }
    });
    benchmark::DoNotOptimize(t_hit.data());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rays = static_cast<double>(state.iterations()) * static_cast<double>(t_hit.size());
  g_raw_ns_per_ray = 1e9 * seconds / rays;
  state.counters["rays_per_s"] = rays / seconds;
  state.counters["ns_per_ray"] = g_raw_ns_per_ray;
  rtcReleaseScene(rtc);
  rtcReleaseDevice(device);
}

// `lateral_m_per_s`: the camera pans sideways at that speed, so that each correlation image is
// exposed at its own pose (sensor.timing); 0 is a still camera.
void RenderBenchmark(benchmark::State& state, bool ideal, const std::vector<std::string>& overrides,
                     const char* scene_text = kScene, double lateral_m_per_s = 0) {
  const Scene scene = ParseScene(scene_text, "bench", ".", overrides);
  RenderSettings settings;
  settings.ideal = ideal;
  const Renderer renderer(scene, LoadSceneMeshes(scene), settings);
  Renderer::ImagePoseArray image_poses;
  for (int k = 0; k < kNumCorrelationImages; ++k)
    image_poses[static_cast<std::size_t>(k)].translation =
        Eigen::Vector3d(lateral_m_per_s * scene.sensor.timing.MidExposureOffset_s(k), 0, 0);
  RenderedFrame frame;
  renderer.Render(0, Rigid3{}, image_poses, &frame);
  int i = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    renderer.Render(++i, Rigid3{}, image_poses, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double samples = static_cast<double>(state.iterations()) *
                         static_cast<double>(frame.depth_m.size()) * renderer.samples_per_pixel();
  state.counters["frames_per_s"] = static_cast<double>(state.iterations()) / seconds;
  state.counters["samples_per_pixel"] = renderer.samples_per_pixel();
  const double ns_per_sample = 1e9 * seconds / samples;
  state.counters["ns_per_sample"] = ns_per_sample;
  if (g_raw_ns_per_ray > 0) {
    state.counters["sample_over_raw_ray"] = ns_per_sample / g_raw_ns_per_ray;
    state.counters["physics_over_raw_ray"] = (ns_per_sample - g_raw_ns_per_ray) / g_raw_ns_per_ray;
  }
}

// The colour camera (colour_renderer.h) at the defaults: `what` 0 = a depth frame and its
// registered colour (rgb/, what `render` writes per frame by default), 1 = the registered colour
// alone (its cost over the depth frame), 2 = the full-resolution colour image (colour/, opt-in).
void ColourBenchmark(benchmark::State& state, int what) {
  const Scene scene = ParseScene(kScene, "bench", ".", {});
  const std::vector<TriangleMesh> meshes = LoadSceneMeshes(scene);
  const Renderer renderer(scene, meshes, RenderSettings{});
  const ColourRenderer colour(scene, meshes, false);
  RenderedFrame frame;
  renderer.Render(0, Rigid3{}, &frame);
  int i = 0;
  double pixels = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    ++i;
    if (what == 0) renderer.Render(i, Rigid3{}, &frame);
    if (what <= 1) {
      const RgbImage img = colour.RenderRegistered(i, Rigid3{}, frame);
      benchmark::DoNotOptimize(img.pixels.data());
      pixels += static_cast<double>(img.width) * img.height;
    } else {
      const RgbImage img = colour.RenderFull(i, Rigid3{});
      benchmark::DoNotOptimize(img.pixels.data());
      pixels += static_cast<double>(img.width) * img.height;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  state.counters["frames_per_s"] = static_cast<double>(state.iterations()) / seconds;
  state.counters["ns_per_colour_pixel"] = 1e9 * seconds / pixels;
  if (g_raw_ns_per_ray > 0)
    state.counters["colour_pixel_over_raw_ray"] = 1e9 * seconds / pixels / g_raw_ns_per_ray;
}

}  // namespace
}  // namespace aquatof

int main(int argc, char** argv) {
  using namespace aquatof;
  benchmark::Initialize(&argc, argv);
  // Raw rays first; its measured cost per ray feeds the ratios of the render benchmarks.
  benchmark::RegisterBenchmark("RawEmbreePrimaryRays", BM_RawEmbreePrimaryRays)
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0)
      ->UseRealTime();
  // Depth + colour at the defaults (target >= 4 frames/s), the colour's own cost, and the opt-in
  // full-resolution colour image.
  benchmark::RegisterBenchmark("DepthPlusRegisteredColour_defaults",
                               [](benchmark::State& s) { ColourBenchmark(s, 0); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("RegisteredColourOnly_512x424",
                               [](benchmark::State& s) { ColourBenchmark(s, 1); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("FullColour_1920x1080",
                               [](benchmark::State& s) { ColourBenchmark(s, 2); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("RenderIdeal_1spp",
                               [](benchmark::State& s) { RenderBenchmark(s, true, {}); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("RenderDefaults_4spp",
                               [](benchmark::State& s) { RenderBenchmark(s, false, {}); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  // The multipath's share of a default frame, on the wall and in a corner.
  benchmark::RegisterBenchmark(
      "RenderDefaults_4spp_without_multipath",
      [](benchmark::State& s) { RenderBenchmark(s, false, {"render.multipath=false"}); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark(
      "RenderCorner_4spp", [](benchmark::State& s) { RenderBenchmark(s, false, {}, kCornerScene); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("RenderCorner_4spp_without_multipath",
                               [](benchmark::State& s) {
                                 RenderBenchmark(s, false, {"render.multipath=false"},
                                                 kCornerScene);
                               })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  // The device's filters' share of a default frame.
  benchmark::RegisterBenchmark("RenderDefaults_4spp_without_device_filters",
                               [](benchmark::State& s) {
                                 RenderBenchmark(s, false,
                                                 {"sensor.decoder.bilateral_filter=false",
                                                  "sensor.decoder.edge_filter=false"});
                               })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark("RenderDefaults_4spp_edge_filter_only",
                               [](benchmark::State& s) {
                                 RenderBenchmark(s, false,
                                                 {"sensor.decoder.bilateral_filter=false"});
                               })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  // Exposure timing: a still frame with it off (one instant), and a camera panning at 1 m/s,
  // whose nine images are each traced at their own pose.
  benchmark::RegisterBenchmark(
      "RenderDefaults_4spp_timing_off",
      [](benchmark::State& s) { RenderBenchmark(s, false, {"sensor.timing.enabled=false"}); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark(
      "RenderDefaults_4spp_moving_1m_per_s",
      [](benchmark::State& s) { RenderBenchmark(s, false, {}, kScene, 1.0); })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RegisterBenchmark(
      "RenderDefaults_4spp_turbidity_particles",
      [](benchmark::State& s) {
        RenderBenchmark(s, false,
                        {"medium.scattering_per_m=0.1", "medium.particles.density_per_m3=2000"});
      })
      ->Unit(benchmark::kMillisecond)
      ->MinTime(3.0)
      ->UseRealTime();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
