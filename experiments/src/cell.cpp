#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/calibration/refractive.h"
#include "aquatof/core/calibration_file.h"
#include "aquatof/core/constants.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "aquatof/core/image_io.h"
#include "aquatof/core/json_reader.h"
#include "aquatof/core/mesh.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/rng.h"
#include "aquatof/experiments/sweep.h"
#include "aquatof/recon/pipeline.h"
#include "aquatof/recon/pipelines.h"
#include "aquatof/score/observed_truth.h"
#include "aquatof/score/score.h"
#include "aquatof/sim/builtin_assets.h"
#include "aquatof/sim/dataset_writer.h"
#include "process.h"

namespace aquatof {
namespace {

using nlohmann::json;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Frame statistics over the dataset: the whole image and a centre patch. With `observed`, the
// same pass over the EXRs also collects the observed truth points.
json FrameStatistics(const Dataset& d, int patch, ObservedTruth* observed) {
  const int w = d.intrinsics.width_px, h = d.intrinsics.height_px;
  const int u0 = w / 2 - patch / 2, v0 = h / 2 - patch / 2;
  std::vector<double> sum(static_cast<std::size_t>(patch) * patch), sum2(sum.size());
  std::vector<int> count(sum.size());
  double valid = 0, total = 0, centre_valid = 0, centre_total = 0, z = 0, tz = 0, tr = 0;
  int truth_count = 0, truth_valid = 0;
  for (const DatasetFrame& f : d.frames) {
    const ExrImage exr = ReadExr(f.exr);
    const ExrChannel* depth = exr.Find("depth");
    const ExrChannel* tx = exr.Find("true_x");
    const ExrChannel* ty = exr.Find("true_y");
    const ExrChannel* tzc = exr.Find("true_z");
    if (!depth || !tx || !ty || !tzc) throw InputError(f.exr.string(), 0, "", "missing channels");
    if (observed) observed->Add(f, w, h, *tx, *ty, *tzc);
    for (std::size_t i = 0; i < depth->pixels.size(); ++i) valid += depth->pixels[i] > 0;
    total += static_cast<double>(depth->pixels.size());
    for (int j = 0; j < patch; ++j)
      for (int i = 0; i < patch; ++i) {
        const std::size_t p = static_cast<std::size_t>(v0 + j) * w + (u0 + i);
        const double dz = static_cast<double>(depth->pixels[p]);
        ++centre_total;
        if (tzc->pixels[p] > 0) {
          tz += static_cast<double>(tzc->pixels[p]);
          tr += Eigen::Vector3d(tx->pixels[p], ty->pixels[p], tzc->pixels[p]).norm();
          ++truth_count;
          truth_valid += dz > 0;
        }
        if (dz > 0) {
          ++centre_valid;
          z += dz;
          const std::size_t k = static_cast<std::size_t>(j * patch + i);
          sum[k] += dz;
          sum2[k] += dz * dz;
          ++count[k];
        }
      }
  }
  double sd = 0;
  int sd_n = 0;
  for (std::size_t k = 0; k < sum.size(); ++k) {
    if (count[k] < 2) continue;
    const double m = sum[k] / count[k];
    sd += std::sqrt(std::max(0.0, sum2[k] / count[k] - m * m));
    ++sd_n;
  }
  json j = {{"count", d.frames.size()},
            {"valid_fraction", valid / total},
            {"centre_patch_px", patch},
            {"centre_valid_fraction", centre_valid / centre_total},
            {"centre_hit_valid_fraction",
             truth_count ? static_cast<double>(truth_valid) / truth_count : 0.0},
            {"centre_reported_z_m", centre_valid > 0 ? z / centre_valid : 0.0},
            {"centre_true_z_m", truth_count ? tz / truth_count : 0.0},
            {"centre_true_range_m", truth_count ? tr / truth_count : 0.0}};
  j["centre_temporal_std_m"] = sd_n ? sd / sd_n : 0.0;
  return j;
}

// The true camera-frame points of every `stride`-th pixel of a frame (EXR true_x/y/z: the hit of
// the pixel-centre ray) with their pixel positions: where a calibrated model should project them.
struct PixelTruth {
  std::vector<Eigen::Vector2d> pixel;
  std::vector<Eigen::Vector3d> point;
};

PixelTruth ReadPixelTruth(const DatasetFrame& f, int w, int h, int stride) {
  const ExrImage exr = ReadExr(f.exr);
  const ExrChannel* tx = exr.Find("true_x");
  const ExrChannel* ty = exr.Find("true_y");
  const ExrChannel* tz = exr.Find("true_z");
  if (!tx || !ty || !tz) throw InputError(f.exr.string(), 0, "", "missing channels");
  PixelTruth t;
  for (int v = stride / 2; v < h; v += stride)
    for (int u = stride / 2; u < w; u += stride) {
      const std::size_t p =
          static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      if (!(tz->pixels[p] > 0)) continue;
      t.pixel.emplace_back(u, v);
      t.point.emplace_back(tx->pixels[p], ty->pixels[p], tz->pixels[p]);
    }
  return t;
}

// RMS, median and maximum distance (px) between the truth's pixels and where `project` puts
// their points (a point it cannot project counts as missing).
json ReprojectionError(
    const PixelTruth& truth,
    const std::function<bool(const Eigen::Vector3d&, Eigen::Vector2d*)>& project) {
  std::vector<double> e;
  double ss = 0;
  for (std::size_t i = 0; i < truth.point.size(); ++i) {
    Eigen::Vector2d px;
    if (!project(truth.point[i], &px)) continue;
    e.push_back((px - truth.pixel[i]).norm());
    ss += e.back() * e.back();
  }
  if (e.empty()) return {{"pixels", 0}};
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  return {{"pixels", e.size()},
          {"missing", truth.point.size() - e.size()},
          {"rms_px", std::sqrt(ss / static_cast<double>(e.size()))},
          {"median_px", sorted[sorted.size() / 2]},
          {"max_px", sorted.back()}};
}

// The cell's calibrations (Experiment::refractive_calibration and the text there): written as
// pinhole_calibration.json / refractive_calibration.json into `dir`; the returned JSON (cell.json's
// "calibration") has their parameters, the focal length against the device's, and how far each
// model projects the frame's true points from their pixels (the model error in the image).
json CellCalibrations(const Experiment& e, std::size_t index, const Dataset& dataset, bool pinhole,
                      bool refractive, const std::filesystem::path& dir,
                      std::filesystem::path* pinhole_file, std::filesystem::path* refractive_file) {
  const double distance_m = e.CellCalibrationDistance(index);
  const RefractiveCamera camera(dataset.intrinsics, FlatPort(dataset.housing));
  std::vector<BoardView> views = SyntheticBoardViews(camera, CheckerboardInnerCorners(),
                                                     CalibrationBoardPoses(distance_m, 25, 20));
  if (e.calibration_corner_noise_px > 0) {
    // One noise draw per calibration distance (from the experiment's seed, not the cell's): the
    // cells of a distance share one calibration, as a camera calibrated once is used everywhere.
    const RandomStream rng(e.seed, 0xca11b5ULL,
                           static_cast<std::uint64_t>(std::llround(distance_m * 1e6)));
    std::uint64_t k = 0;
    for (BoardView& v : views)
      for (Eigen::Vector2d& p : v.image_points) {
        p.x() += e.calibration_corner_noise_px * rng.Normal(k++);
        p.y() += e.calibration_corner_noise_px * rng.Normal(k++);
      }
  }
  const int w = dataset.intrinsics.width_px, h = dataset.intrinsics.height_px;
  const PixelTruth truth = ReadPixelTruth(dataset.frames.front(), w, h, 4);
  json out = {{"distance_m", distance_m},
              {"views", views.size()},
              {"corner_noise_px", e.calibration_corner_noise_px},
              {"device_fx_px", dataset.intrinsics.fx_px}};
  if (pinhole) {
    // The thesis's calibration: a pinhole fitted in the water to board corners at the working
    // distance.
    const Calibration c = CalibratePinhole(views, w, h, {});
    *pinhole_file = dir / "pinhole_calibration.json";
    WriteCalibration(*pinhole_file, c, true);
    const Intrinsics& k = c.intrinsics;
    out["pinhole"] = {{"fx_px", k.fx_px},
                      {"fy_px", k.fy_px},
                      {"cx_px", k.cx_px},
                      {"cy_px", k.cy_px},
                      {"fx_ratio", k.fx_px / dataset.intrinsics.fx_px},
                      {"fy_ratio", k.fy_px / dataset.intrinsics.fy_px},
                      {"rms_px", c.rms_px},
                      {"reprojection",
                       ReprojectionError(truth, [&](const Eigen::Vector3d& p, Eigen::Vector2d* px) {
                         if (!(p.z() > 0)) return false;
                         *px = PixelFromDistorted(k, Distort(k, p.head<2>() / p.z()));
                         return true;
                       })}};
  }
  if (refractive) {
    if (!dataset.housing.present)
      throw InputError(e.file.string(), 0, "measure.reconstruct.refractive_calibration",
                       "the scene has no housing");
    RefractiveCalibrationInput in;
    in.views = views;
    in.air_intrinsics = dataset.intrinsics;
    in.nominal = dataset.housing;
    const RefractiveCalibrationResult r = CalibrateRefractive(in, {});
    if (!r.converged)
      throw RuntimeError("the refractive calibration did not converge: " + r.solver_brief);
    *refractive_file = dir / "refractive_calibration.json";
    WriteCalibration(*refractive_file, r.calibration, true);
    const Housing& hs = *r.calibration.housing;
    const RefractiveCamera estimated(r.calibration.intrinsics, FlatPort(hs));
    const Eigen::Vector3d n_true = FlatPort(dataset.housing).normal();
    const Eigen::Vector3d n_estimated = PortNormal(hs.tilt_rad);
    out["refractive"] = {
        {"air_gap_m", hs.air_gap_m},
        {"air_gap_error_m", hs.air_gap_m - dataset.housing.air_gap_m},
        {"normal_error_deg",
         std::atan2(n_estimated.cross(n_true).norm(), n_estimated.dot(n_true)) / kDegToRad},
        {"fx_ratio", r.calibration.intrinsics.fx_px / dataset.intrinsics.fx_px},
        {"rms_px", r.calibration.rms_px},
        {"reprojection",
         ReprojectionError(truth, [&](const Eigen::Vector3d& p, Eigen::Vector2d* px) {
           const RefractiveCamera::Projection pr = estimated.Project(p);
           if (pr.status != RayStatus::kOk) return false;
           *px = pr.pixel;
           return true;
         })}};
  }
  return out;
}

}  // namespace

json ReadCellRecord(const std::filesystem::path& file, const Experiment& e) {
  const JsonNode cell = JsonNode::Load(file);
  const JsonNode format = cell.At("format");
  if (format.String() != kCellFormat)
    format.Fail("unsupported format '" + format.String() + "' (expected " + kCellFormat + ")");
  cell.At("overrides").Strings();
  if (!cell.At("seed").IsNumber()) cell.At("seed").Fail("expected a number");
  // A number where Collect reads one with a default (absent is fine, null is not).
  auto optional_number = [](const JsonNode& object, const char* key) {
    if (object.Has(key)) object.At(key).Number();
  };
  // A number or null (a NaN written as null) where Collect tests for a number.
  auto number_or_null = [](const JsonNode& object, const char* key) {
    if (const std::optional<JsonNode> v = object.Optional(key); v && !v->IsNumber())
      v->Fail("expected a number or null");
  };
  const JsonNode frames = cell.At("frames");
  for (const char* key :
       {"count", "valid_fraction", "centre_valid_fraction", "centre_hit_valid_fraction",
        "centre_reported_z_m", "centre_true_z_m", "centre_temporal_std_m"})
    optional_number(frames, key);
  if (!e.pipelines.empty()) {
    const JsonNode pipelines = cell.At("pipelines");
    for (const std::string& p : e.pipelines) {
      const JsonNode pj = pipelines.At(p);
      const JsonNode score = pj.At("score");
      for (const char* key : {"n_points", "mean_m", "mean_abs_m", "std_m", "rms_m", "median_abs_m",
                              "p95_abs_m", "completeness", "fscore", "flatness_rms_m"})
        number_or_null(score, key);
      if (const std::optional<JsonNode> observed = pj.Optional("observed"))
        for (const char* key : {"completeness", "fscore"}) observed->At(key).Number();
      if (const std::optional<JsonNode> aligned = pj.Optional("score_aligned"))
        for (const char* key : {"mean_abs_m", "std_m"}) {
          aligned->At(key);
          number_or_null(*aligned, key);
        }
      const JsonNode recon = pj.At("recon");
      for (const char* key : {"frames", "tracked", "resets"})
        if (recon.Has(key)) recon.At(key).Integer();
      if (recon.Has("tracking")) recon.Bool("tracking", true);
      optional_number(recon, "frames_per_s");
    }
  }
  if (const std::optional<JsonNode> calibration = cell.Optional("calibration"))
    for (const char* model : {"pinhole", "refractive"})
      if (const std::optional<JsonNode> m = calibration->Optional(model)) {
        m->At("fx_ratio").Number();
        optional_number(m->At("reprojection"), "rms_px");
      }
  return cell.value();
}

std::filesystem::path CellDir(const std::filesystem::path& results_dir, std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof(name), "cell_%04zu", index);
  return results_dir / "cells" / name;
}

bool CellDone(const std::filesystem::path& results_dir, std::size_t index) {
  return std::filesystem::exists(CellDir(results_dir, index) / "cell.json");
}

void RunCell(const Experiment& e, std::size_t index, const std::filesystem::path& results_dir) {
  runner::FollowTheRunner();
  if (index >= e.num_cells())
    throw InputError("--cell", 0, "",
                     "cell " + std::to_string(index) + " does not exist (the experiment has " +
                         std::to_string(e.num_cells()) + ")");
  const std::filesystem::path dir = CellDir(results_dir, index);
  std::filesystem::create_directories(dir);
  json cell = {{"format", kCellFormat}, {"experiment", e.name}, {"cell", index}};
  json params = json::object();
  for (const auto& [k, v] : e.CellParameters(index)) params[k] = v;
  cell["parameters"] = params;
  const std::vector<std::string> overrides = e.CellOverrides(index);
  cell["overrides"] = overrides;
  cell["seed"] = e.CellSeed(index);
  cell["recon_overrides"] = e.CellReconOverrides(index);
  json timing = json::object();

  auto t0 = std::chrono::steady_clock::now();
  RenderJob render;
  render.scene_file = e.scene;
  render.overrides = overrides;
  // A cell measures depth only; its dataset is removed after it unless kept, so the colour
  // camera (which does not change a depth byte) is rendered only for a kept one.
  if (!e.keep_datasets) render.overrides.push_back("colour.enabled=false");
  render.out = dir / "dataset";
  render.force = true;
  render.ideal = e.ideal;
  if (e.frames > 0) render.frames = e.frames;
  const RenderSummary rendered = RenderDataset(render);
  timing["render"] = Seconds(t0);
  // The render's warnings (render_checks.h: one line each), in the cell's log as `aquatof
  // render` prints them, and in cell.json.
  for (const std::string& w : rendered.warnings)
    std::fprintf(stderr, "aquatof: warning: %s\n", w.c_str());
  cell["render_warnings"] = rendered.warnings;

  t0 = std::chrono::steady_clock::now();
  const Dataset dataset = ReadDataset(render.out);
  ObservedTruth observed;
  cell["frames"] = FrameStatistics(dataset, e.patch_px, e.pipelines.empty() ? nullptr : &observed);
  timing["measure"] = Seconds(t0);

  json pipelines = json::object();
  double t_recon = 0, t_score = 0;
  if (!e.pipelines.empty()) {
    const TriangleMesh truth = ReadPly(dataset.truth_ply);
    std::filesystem::path pinhole_calib, refractive_calib;
    const bool pinhole = e.UsesCalibration(PipelineCalibration::kPinhole);
    const bool refractive =
        e.refractive_calibration && e.UsesCalibration(PipelineCalibration::kRefractiveOptional);
    if (pinhole || refractive) {
      const auto tc = std::chrono::steady_clock::now();
      cell["calibration"] = CellCalibrations(e, index, dataset, pinhole, refractive, dir,
                                             &pinhole_calib, &refractive_calib);
      timing["calibrate"] = Seconds(tc);
    }
    for (const std::string& p : e.pipelines) {
      ReconstructJob job;
      job.dataset = render.out;
      job.pipeline = p;
      job.out = dir / ("recon_" + p);
      job.force = true;
      job.overrides = e.CellReconOverrides(index);
      const PipelineCalibration need = FindPipeline(p)->calibration;
      if (need == PipelineCalibration::kPinhole) job.calib = pinhole_calib;
      if (need == PipelineCalibration::kRefractiveOptional) job.calib = refractive_calib;
      auto tr = std::chrono::steady_clock::now();
      const ReconstructSummary s = Reconstruct(job);
      t_recon += Seconds(tr);
      tr = std::chrono::steady_clock::now();
      ScoreOptions so;
      so.tau_m = e.score_tau_m;
      so.align = e.score_align == "icp" ? ScoreOptions::Align::kIcp : ScoreOptions::Align::kNone;
      const TriangleMesh recon_mesh = ReadPly(job.out / "mesh.ply");
      const ScoreResult score = Score(recon_mesh, truth, so);
      // With known poses the absolute error includes the bias; the thesis's protocol aligns
      // first (CloudCompare ICP), which leaves the shape error: both are reported, and the
      // aligned heat map is the analogue of the thesis's Fig. 4.12.
      json aligned_json = nullptr;
      if (so.align == ScoreOptions::Align::kNone && !recon_mesh.vertices.empty()) {
        ScoreOptions ao = so;
        ao.align = ScoreOptions::Align::kIcp;
        const ScoreResult aligned = Score(recon_mesh, truth, ao);
        aligned_json = json::parse(ScoreJson(aligned));
        TriangleMesh moved = recon_mesh;
        for (Eigen::Vector3d& v : moved.vertices)
          v = aligned.transform.topLeftCorner<3, 3>() * v +
              aligned.transform.topRightCorner<3, 1>();
        WriteHeatmapPly(job.out / "heatmap_aligned.ply", moved, aligned.signed_distances);
      }
      WriteHistogramCsv(job.out / "histogram.csv", score.signed_distances, 0.0005, 0.15);
      TriangleMesh mesh = recon_mesh;
      for (Eigen::Vector3d& v : mesh.vertices)
        v = score.transform.topLeftCorner<3, 3>() * v + score.transform.topRightCorner<3, 1>();
      WriteHeatmapPly(job.out / "heatmap.ply", mesh, score.signed_distances);
      // Completeness of what was in view: the observed truth points within tau of the (aligned)
      // reconstruction, i.e. the precision of those points scored against the mesh.
      json observed_json = nullptr;
      if (const auto o = ScoreObserved(observed, mesh, so, score.precision)) {
        observed_json = {
            {"points", o->points}, {"completeness", o->completeness}, {"fscore", o->fscore}};
      }
      t_score += Seconds(tr);
      pipelines[p] = {{"score", json::parse(ScoreJson(score))},
                      {"observed", observed_json},
                      {"score_aligned", aligned_json},
                      {"recon",
                       {{"frames", s.frames},
                        {"tracking", s.tracking},
                        {"tracked", s.tracked},
                        {"resets", s.resets},
                        {"mesh_triangles", s.mesh_triangles},
                        {"frames_per_s", s.frames_per_second}}}};
    }
  }
  timing["reconstruct"] = t_recon;
  timing["score"] = t_score;
  cell["pipelines"] = pipelines;
  cell["timing_s"] = timing;
  cell["status"] = "ok";
  if (!e.keep_datasets) std::filesystem::remove_all(render.out);
  WriteFileAtomic(dir / "cell.json", cell.dump(2) + "\n", true);
}

}  // namespace aquatof
