// aquatof reconstruct DATASET --pipeline P --out DIR.
#include <cstdio>

#include "aquatof/recon/pipeline.h"
#include "command.h"

namespace aquatof::cli {
namespace {

class ReconstructCommand : public Command {
 public:
  CLI::App* Add(CLI::App& app, int* threads) override {
    CLI::App* sub = app.add_subcommand(
        "reconstruct", "reconstruct a dataset or recording into a mesh with a pipeline");
    sub->add_option("dataset", dataset_, "dataset directory (or TUM-style sequence)")->required();
    sub->add_option("--pipeline", job_.pipeline, "raw | calib | median | thesis | exact | pinhole")
        ->required();
    sub->add_option("--out", out_, "output directory")->required();
    sub->add_option("--calib", calib_, "calibration JSON (aquatof calibrate)");
    sub->add_option("--backscatter", backscatter_,
                    "reference dataset (open water, same sensor, housing and water; both "
                    "rendered with --raw): its near-field phasor is subtracted before decoding");
    sub->add_option("--set", job_.overrides, "override a stage parameter: key.path=value");
    AddThreadsOption(sub, threads);
    sub->add_flag("--force", job_.force, "replace an existing output directory");
    return sub;
  }
  int Run() override {
    job_.dataset = dataset_;
    job_.out = out_;
    job_.calib = calib_;
    job_.backscatter = backscatter_;
    const ReconstructSummary s = Reconstruct(job_, ProgressPrinter("reconstruct"));
    std::printf("aquatof reconstruct: %s, pipeline %s\n", dataset_.c_str(), job_.pipeline.c_str());
    std::printf("  frames:   %d (%.2f s, %.1f frames/s), %s\n", s.frames, s.seconds,
                s.frames_per_second, TrackingSummary(s).c_str());
    std::printf("  mesh:     %zu triangles\n", s.mesh_triangles);
    std::printf("  files:    %s/ (mesh.ply, cloud.ply, trajectory.txt, stats.json, config.json)\n",
                s.out.string().c_str());
    return kExitOk;
  }

 private:
  ReconstructJob job_;
  std::string dataset_, out_, calib_, backscatter_;
};

}  // namespace
}  // namespace aquatof::cli

AQUATOF_REGISTER_COMMAND(20, aquatof::cli::ReconstructCommand)
