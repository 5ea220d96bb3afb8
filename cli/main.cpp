// aquatof: the command-line entry point. Subcommands dispatch to the libraries; this is the
// only place that prints or exits. Exit codes: 0 success, 1 runtime failure, 2 bad input.
#include <aquatof_demo_scene.h>
#include <malloc.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/recon/pipeline.h"
#include "aquatof/sim/dataset_writer.h"
#include "aquatof/sim/scene.h"

namespace {

constexpr int kExitRuntime = 1;
constexpr int kExitBadInput = 2;

std::string OneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

std::function<void(int, int)> ProgressPrinter(const char* what) {
  const bool tty = isatty(fileno(stderr));
  return [tty, what](int done, int total) {
    if (tty) {
      std::fprintf(stderr, "\r%s: frame %d/%d", what, done, total);
      if (done == total) std::fprintf(stderr, "\n");
    } else if (done == total || done % 10 == 0) {
      std::fprintf(stderr, "%s: frame %d/%d\n", what, done, total);
    }
  };
}

void PrintRenderSummary(const aquatof::RenderSummary& s) {
  double valid = 0;
  for (const auto& f : s.per_frame) valid += f.valid_fraction;
  valid /= static_cast<double>(std::max<std::size_t>(1, s.per_frame.size()));
  const auto& f0 = s.per_frame.front();
  std::printf("  frames:            %d (%.2f s rendering, %.1f frames/s)\n", s.frames,
              s.seconds_rendering, s.frames / std::max(1e-9, s.seconds_rendering));
  std::printf("  valid pixels:      %.1f %% (mean over frames)\n", 100.0 * valid);
  if (f0.centre_true_z_m > 0) {
    std::printf("  centre pixel, frame 0: reported Z %.3f m, true z %.3f m, true range %.3f m",
                f0.centre_reported_z_m, f0.centre_true_z_m, f0.centre_true_range_m);
    if (f0.centre_reported_z_m > 0)
      std::printf(" (reported / true z = %.3f)", f0.centre_reported_z_m / f0.centre_true_z_m);
    std::printf("\n");
  }
  std::printf(
      "  files:             %s/ (depth/, ir/, exr/, groundtruth.txt, depth.txt, "
      "truth.ply, dataset.json, scene.yaml)\n",
      s.out.string().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  // Frames allocate and free multi-megabyte buffers; glibc would return each to the kernel
  // (mmap above 128 KiB), and on this kind of VM every page fault of the next allocation costs
  // ~20 us (~25 ms per 5 MB frame buffer). Keep freed memory in the heap instead.
  mallopt(M_MMAP_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  CLI::App app{
      "aquatof: a physical simulator and validation testbench for time-of-flight depth "
      "cameras under water"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "aquatof 0.1.0");
  int threads = 0;
  app.add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);

  aquatof::RenderJob job;
  std::string scene_file, out;
  std::optional<int> frames;
  std::optional<std::uint64_t> seed;
  CLI::App* render = app.add_subcommand("render", "render a scene into a dataset directory");
  render->add_option("scene", scene_file, "scene file (YAML)")->required();
  render->add_option("--out", out, "output dataset directory")->required();
  render->add_option("--set", job.overrides, "override a scene key: key.path=value")
      ->allow_extra_args(false);
  render->add_option("--frames", frames, "number of frames (default: camera.frames)")
      ->check(CLI::Range(1, 1000000));
  render->add_option("--seed", seed, "random seed (default: render.seed)");
  render->add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  render->add_flag("--ideal", job.ideal,
                   "pixel-centre ray only; no noise, turbidity, particles, multipath, amplitude "
                   "threshold or EXR quantisation");
  render->add_flag("--raw", job.raw, "also write the 9 correlation samples per pixel (raw/)");
  render->add_flag("--force", job.force, "replace an existing output directory");

  aquatof::ReconstructJob recon_job;
  std::string recon_dataset, recon_out, recon_calib;
  CLI::App* reconstruct = app.add_subcommand(
      "reconstruct", "reconstruct a dataset or recording into a mesh with a pipeline");
  reconstruct->add_option("dataset", recon_dataset, "dataset directory (or TUM-style sequence)")
      ->required();
  reconstruct->add_option("--pipeline", recon_job.pipeline, "raw | calib | median | thesis | exact")
      ->required();
  reconstruct->add_option("--out", recon_out, "output directory")->required();
  reconstruct->add_option("--calib", recon_calib, "calibration JSON (aquatof calibrate)");
  reconstruct->add_option("--set", recon_job.overrides,
                          "override a stage parameter: key.path=value");
  reconstruct->add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  reconstruct->add_flag("--force", recon_job.force, "replace an existing output directory");

  std::string demo_out = "out/demo";
  bool demo_force = false;
  std::optional<int> demo_frames;
  CLI::App* demo =
      app.add_subcommand("demo", "render the built-in pool-wall scan and summarise it");
  demo->add_option("--out", demo_out, "output directory (default out/demo)");
  demo->add_option("--frames", demo_frames, "number of frames")->check(CLI::Range(1, 1000000));
  demo->add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  demo->add_flag("--force", demo_force, "replace an existing output directory");

  // A mistyped subcommand would otherwise be reported as "a subcommand is required".
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string name = argv[1];
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({})) known |= sub->get_name() == name;
    if (!known) {
      std::fprintf(
          stderr, "aquatof: error: unknown subcommand '%s' (expected: render, reconstruct, demo)\n",
          OneLine(name).c_str());
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "aquatof: error: %s (see aquatof --help)\n", OneLine(e.what()).c_str());
    return kExitBadInput;
  }

  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  static_cast<std::size_t>(threads));
  try {
    if (render->parsed()) {
      job.scene_file = scene_file;
      job.out = out;
      job.frames = frames;
      job.seed = seed;
      const aquatof::RenderSummary s = aquatof::RenderDataset(job, ProgressPrinter("render"));
      std::printf("aquatof render: %s\n", scene_file.c_str());
      PrintRenderSummary(s);
    } else if (reconstruct->parsed()) {
      recon_job.dataset = recon_dataset;
      recon_job.out = recon_out;
      recon_job.calib = recon_calib;
      const aquatof::ReconstructSummary s =
          aquatof::Reconstruct(recon_job, ProgressPrinter("reconstruct"));
      std::printf("aquatof reconstruct: %s, pipeline %s\n", recon_dataset.c_str(),
                  recon_job.pipeline.c_str());
      std::printf("  frames:   %d (%.2f s, %.1f frames/s), tracked %d, resets %d\n", s.frames,
                  s.seconds, s.frames_per_second, s.tracked, s.resets);
      std::printf("  mesh:     %zu triangles\n", s.mesh_triangles);
      std::printf(
          "  files:    %s/ (mesh.ply, cloud.ply, trajectory.txt, stats.json, config.json)\n",
          s.out.string().c_str());
    } else if (demo->parsed()) {
      job.scene_file = "scenes/pool_wall.yaml (built in)";
      job.out = demo_out;
      job.force = demo_force;
      job.frames = demo_frames;
      const aquatof::Scene scene =
          aquatof::ParseScene(kDemoSceneYaml, "scenes/pool_wall.yaml (built in)", ".", {});
      const aquatof::RenderSummary s = aquatof::RenderDataset(scene, job, ProgressPrinter("demo"));
      std::printf(
          "aquatof demo: a hand-held scan of a tiled pool wall 0.5 m away, under water "
          "(Kinect v2, 2 mm air gap, 3 mm Perspex, fresh water at 20 C)\n");
      PrintRenderSummary(s);
    }
  } catch (const aquatof::InputError& e) {
    std::fprintf(stderr, "aquatof: error: %s\n", OneLine(e.what()).c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aquatof: failure: %s\n", OneLine(e.what()).c_str());
    return kExitRuntime;
  }
  return 0;
}
