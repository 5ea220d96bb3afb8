// TSDF integration, raycasting and marching cubes (recon/README.md, fusion): ms per 512 x 424 frame
// in the thesis's volume (256^3 voxels at 384 voxels per metre).
//
//   build/bench/tsdf_bench [--benchmark_filter=Raycast] [--benchmark_repetitions=3]
//
// Scenes, exact ray distances (no noise), Kinect v2 intrinsics with distortion:
//  - sphere: radius 0.1 m, 0.45 m in front of the camera, volume centred on it (9 % of the
//    pixels see it);
//  - plane:  fronto-parallel at 0.5 m, filling the whole image; the default volume origin
//    (x, y in [-1/3, 1/3] m, z from 0.1 m), so the plane crosses the volume from side to side
//    (92 % of the pixels hit it inside the volume): the worst case for both stages.
// Integrate runs on a volume that already holds the frame (its blocks are allocated, the steady
// state of fusion); IntegrateFirstFrame includes allocation and the empty-space table. Raycast
// runs from the integrated pose. OrbitIntegrateAndRaycast is the fusion loop minus tracking.
// Every benchmark runs with 1 TBB thread and with 2 (all of this machine): with one, the CPU
// column is the whole work and stays meaningful on a shared machine; the 2-thread wall clock is
// what the 30 frames/s target is about. Counters: ms_per_frame, frames_per_s (wall clock), and
// budget_fraction = ms_per_frame / 33.3 ms, the share of a 30 frames/s frame (track + integrate +
// raycast) the stage takes.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <vector>

#include "aquatof/recon/projective_model.h"
#include "aquatof/recon/tsdf.h"

namespace aquatof {
namespace {

struct Scene {
  TsdfOptions options;
  Rigid3 world_from_camera;
  std::vector<float> distance;
};

Scene SphereScene(const PinholeModel& model) {
  Scene scene;
  scene.options.origin_m = Eigen::Vector3d::Constant(-128.0 / 384.0);  // centred on the sphere
  // Camera at -0.45 m on z looking at the origin (+z forward): identity rotation.
  scene.world_from_camera.translation = Eigen::Vector3d(0, 0, -0.45);
  scene.distance.assign(static_cast<std::size_t>(model.width()) * model.height(), 0.0f);
  const double radius = 0.1;
  for (int v = 0; v < model.height(); ++v)
    for (int u = 0; u < model.width(); ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (!ray.valid) continue;
      const Eigen::Vector3d o = scene.world_from_camera * ray.origin.cast<double>();
      const Eigen::Vector3d d = ray.direction.cast<double>();
      const double b = o.dot(d), disc = b * b - (o.squaredNorm() - radius * radius);
      if (disc > 0)
        scene.distance[static_cast<std::size_t>(v) * model.width() + u] =
            static_cast<float>(-b - std::sqrt(disc));
    }
  return scene;
}

Scene PlaneScene(const PinholeModel& model) {
  Scene scene;
  scene.distance.assign(static_cast<std::size_t>(model.width()) * model.height(), 0.0f);
  for (int v = 0; v < model.height(); ++v)
    for (int u = 0; u < model.width(); ++u) {
      const MeasurementRay& ray = model.Ray(u, v);
      if (ray.valid && ray.direction.z() > 0)
        scene.distance[static_cast<std::size_t>(v) * model.width() + u] =
            static_cast<float>(0.5 / static_cast<double>(ray.direction.z()));
    }
  return scene;
}

Scene MakeScene(const PinholeModel& model, int which) {
  return which == 0 ? SphereScene(model) : PlaneScene(model);
}

void Report(benchmark::State& state, std::chrono::steady_clock::time_point t0) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double ms = 1e3 * seconds / static_cast<double>(state.iterations());
  state.counters["ms_per_frame"] = ms;
  state.counters["frames_per_s"] = 1e3 / ms;
  state.counters["budget_fraction"] = ms / (1e3 / 30.0);
}

void BM_Integrate(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(state.range(1)));
  const PinholeModel model(Intrinsics::KinectV2());
  const Scene scene = MakeScene(model, static_cast<int>(state.range(0)));
  TsdfVolume volume(scene.options);
  volume.Integrate(model, scene.distance, scene.world_from_camera);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) volume.Integrate(model, scene.distance, scene.world_from_camera);
  Report(state, t0);
  state.counters["blocks"] = volume.num_allocated_blocks();
}

void BM_IntegrateFirstFrame(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(state.range(1)));
  const PinholeModel model(Intrinsics::KinectV2());
  const Scene scene = MakeScene(model, static_cast<int>(state.range(0)));
  TsdfVolume volume(scene.options);
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    volume.Reset();
    volume.Integrate(model, scene.distance, scene.world_from_camera);
  }
  Report(state, t0);
}

void BM_Raycast(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(state.range(1)));
  const PinholeModel model(Intrinsics::KinectV2());
  const Scene scene = MakeScene(model, static_cast<int>(state.range(0)));
  TsdfVolume volume(scene.options);
  volume.Integrate(model, scene.distance, scene.world_from_camera);
  int hits = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const TsdfVolume::RaycastResult cast = volume.Raycast(model, scene.world_from_camera);
    benchmark::DoNotOptimize(cast.distance.data());
    hits = 0;
    for (float d : cast.distance) hits += d > 0;
  }
  Report(state, t0);
  state.counters["hit_pixels"] = hits;
}

void BM_ExtractMesh(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(state.range(1)));
  const PinholeModel model(Intrinsics::KinectV2());
  const Scene scene = MakeScene(model, static_cast<int>(state.range(0)));
  TsdfVolume volume(scene.options);
  volume.Integrate(model, scene.distance, scene.world_from_camera);
  std::size_t triangles = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const TriangleMesh mesh = volume.ExtractMesh();
    triangles = mesh.triangles.size();
  }
  Report(state, t0);
  state.counters["triangles"] = static_cast<double>(triangles);
}

// The fusion loop without tracking: a camera orbiting the sphere at 0.45 m, 5 degrees per frame
// (72 frames per turn), each frame integrated and then raycast from its pose; the
// volume persists, so new blocks keep appearing as in a scan. Argument: threads.
void BM_OrbitIntegrateAndRaycast(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(state.range(0)));
  const PinholeModel model(Intrinsics::KinectV2());
  const Scene sphere = SphereScene(model);
  // Turning the camera about the world y axis, which passes through the sphere's centre, leaves
  // its view of the sphere, and so the frame, unchanged.
  std::vector<Rigid3> poses;
  for (int i = 0; i < 72; ++i) {
    const Eigen::Quaterniond turn(
        Eigen::AngleAxisd(i * 5.0 * 3.14159265358979 / 180.0, Eigen::Vector3d::UnitY()));
    poses.push_back(
        {turn * sphere.world_from_camera.rotation, turn * sphere.world_from_camera.translation});
  }
  TsdfVolume volume(sphere.options);
  std::size_t i = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    volume.Integrate(model, sphere.distance, poses[i % poses.size()]);
    const TsdfVolume::RaycastResult cast = volume.Raycast(model, poses[i % poses.size()]);
    benchmark::DoNotOptimize(cast.distance.data());
    ++i;
  }
  Report(state, t0);
  state.counters["blocks"] = volume.num_allocated_blocks();
}
BENCHMARK(BM_OrbitIntegrateAndRaycast)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Arguments: plane (0: sphere, 1: plane), threads (TBB threads: 1, or 2 = all of this machine).
// With one thread the CPU time column is the whole work, which stays meaningful when the machine
// is shared; the 2-thread wall clock is the figure the 30 frames/s target is about.
void SceneArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"plane", "threads"})
      ->ArgsProduct({{0, 1}, {1, 2}})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}
BENCHMARK(BM_Integrate)->Apply(SceneArgs);
BENCHMARK(BM_IntegrateFirstFrame)->Apply(SceneArgs);
BENCHMARK(BM_Raycast)->Apply(SceneArgs);
BENCHMARK(BM_ExtractMesh)->Apply(SceneArgs);

}  // namespace
}  // namespace aquatof

BENCHMARK_MAIN();
