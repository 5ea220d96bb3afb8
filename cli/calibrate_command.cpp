// aquatof calibrate IMAGES_DIR|DATASET_DIR --model pinhole|refractive --out CALIB.json.
#include <cstdio>

#include "aquatof/calibration/calibrate_job.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/error.h"
#include "command.h"

namespace aquatof::cli {
namespace {

class CalibrateCommand : public Command {
 public:
  CLI::App* Add(CLI::App& app, int* threads) override {
    threads_ = threads;
    CLI::App* sub = app.add_subcommand(
        "calibrate", "calibrate the camera (in its housing) from checkerboard images");
    sub->add_option("input", input_, "dataset directory or folder of PNG board images")->required();
    sub->add_option("--model", job_.model, "pinhole | refractive")->required();
    sub->add_option("--out", out_, "calibration JSON to write")->required();
    sub->add_option("--board", job_.board, "SQUARESxSQUARES:SQUARE_M (default 7x8:0.030)");
    sub->add_option("--air-intrinsics", air_, "in-air pinhole calibration (aquatof calibrate)");
    sub->add_flag("--use-depth", job_.use_depth, "add ToF range residuals of the board plane");
    sub->add_option("--max-iterations", job_.refractive.max_iterations,
                    "refractive model: Ceres iterations per solve (default 200); a fit that does "
                    "not converge within them writes nothing and exits 1");
    AddThreadsOption(sub, threads);
    sub->add_flag("--force", job_.force, "replace an existing output file");
    return sub;
  }

  int Run() override {
    if (job_.refractive.max_iterations < 1)
      throw InputError("", 0, "--max-iterations",
                       "is " + std::to_string(job_.refractive.max_iterations) + ", allowed >= 1");
    job_.input = input_;
    job_.out = out_;
    job_.air_intrinsics = air_;
    job_.threads = threads_ ? *threads_ : 0;
    const CalibrateSummary s = RunCalibration(job_);
    std::printf("aquatof calibrate: %s, model %s%s\n", input_.c_str(), job_.model.c_str(),
                job_.use_depth ? " with ToF ranges" : "");
    std::printf("  images:   %zu, board found in %d (%.2f s detection)\n", s.images.size(),
                s.boards, s.seconds_detection);
    for (const CalibrateImageResult& im : s.images) {
      if (im.found) {
        std::printf("    %-24s %2d corners  %.3f px", im.name.c_str(), im.corners, im.rms_px);
        if (im.depth_samples > 0) std::printf("  %5d ToF samples", im.depth_samples);
        std::printf("\n");
      } else {
        std::printf("    %-24s failed: %s\n", im.name.c_str(), im.message.c_str());
      }
    }
    const Calibration& c = s.calibration;
    const Intrinsics& k = c.intrinsics;
    auto sd = [&](const char* key, double scale) {
      return c.std.count(key) ? scale * c.std.at(key) : 0.0;
    };
    std::printf(
        "  intrinsics (%s): fx %.2f fy %.2f cx %.2f cy %.2f  k1 %.4f k2 %.4f p1 %.5f "
        "p2 %.5f k3 %.4f\n",
        s.intrinsics_source.c_str(), k.fx_px, k.fy_px, k.cx_px, k.cy_px, k.k1, k.k2, k.p1, k.p2,
        k.k3);
    if (c.housing) {
      const CalibrationHousing& h = *c.housing;
      std::printf(
          "  housing:  air gap %.3f mm (std %.3f), normal [%.5f %.5f %.5f] (std %.3f deg), "
          "thickness %.2f mm, n_water %.4f\n",
          1e3 * h.air_gap_m, sd("air_gap_m", 1e3), h.normal_in_camera.x(), h.normal_in_camera.y(),
          h.normal_in_camera.z(), sd("normal_deg", 1.0), 1e3 * h.thickness_m, h.n_water);
      const RefractiveCalibrationResult& r = s.refractive;
      std::printf("  fit:      RMS %.3f px (corner sigma %.3f px, %d outlier corners)", c.rms_px,
                  r.corner_sigma_px, r.outlier_corners);
      if (r.depth_samples > 0)
        std::printf(", ToF %d samples, RMS %.2f mm", r.depth_samples, 1e3 * r.depth_rms_m);
      std::printf(", %.2f s\n", s.seconds_solve);
      std::printf("  solver:   %s\n", s.solver_brief.c_str());
    } else {
      std::printf("  fit:      RMS %.3f px, %.2f s\n", c.rms_px, s.seconds_solve);
    }
    if (!s.converged) {
      std::fprintf(stderr,
                   "aquatof: error: the calibration did not converge, nothing written: %s\n",
                   OneLine(s.solver_brief).c_str());
      std::fprintf(stderr, "%s\n", s.solver_report.c_str());
      return kExitRuntime;
    }
    std::printf("  file:     %s\n", out_.c_str());
    return kExitOk;
  }

 private:
  CalibrateJob job_;
  std::string input_, out_, air_;
  int* threads_ = nullptr;
};

}  // namespace
}  // namespace aquatof::cli

AQUATOF_REGISTER_COMMAND(32, aquatof::cli::CalibrateCommand)
