#include "aquatof/recon/pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aquatof/core/calibration_file.h"
#include "aquatof/core/config.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "aquatof/core/mesh.h"
#include "aquatof/core/refractive_camera.h"
#include "aquatof/core/version.h"
#include "aquatof/recon/corrections.h"
#include "aquatof/recon/fusion.h"
#include "aquatof/recon/median_filter.h"
#include "aquatof/recon/refractive_model.h"

namespace aquatof {
namespace {

using nlohmann::json;

struct PipelineOptions {
  MedianFilterOptions median;
  ThesisTofOptions tof;
  Housing thesis_housing;  // the distances the thesis's ToF correction removes
  ThesisRefractionOptions refraction;
  FusionOptions fusion;
  int cloud_pixel_stride = 4;
  int first_frame = 0;
  int max_frames = 0;  // 0 = all
  int frame_stride = 1;
  bool write_obj = false, write_stl = false;
};

// --set keys for the stages; a strict document (unknown keys are errors naming the override).
PipelineOptions ParseOptions(const std::vector<std::string>& overrides, const Dataset& dataset) {
  PipelineOptions o;
  // The thesis's distances are the dataset's housing's unless overridden.
  o.thesis_housing = dataset.housing;
  if (!o.thesis_housing.present) o.thesis_housing.air_gap_m = o.thesis_housing.thickness_m = 0.0;
  ConfigDocument doc = ConfigDocument::Parse("{}", "--set");
  doc.ApplyOverrides(overrides);
  ConfigNode root = doc.Root();
  if (auto m = root.Optional("median")) {
    o.median.window = static_cast<int>(m->GetInt("window", o.median.window));
    const std::string method = m->GetString("method", "histogram");
    if (method == "histogram")
      o.median.method = MedianFilterOptions::Method::kHistogram;
    else if (method == "sort")
      o.median.method = MedianFilterOptions::Method::kSort;
    else
      m->Child("method").Fail("expected histogram or sort");
  }
  if (auto t = root.Optional("thesis")) {
    if (auto f = t->Optional("tof")) {
      o.tof.n_air = f->GetDouble("n_air", o.tof.n_air);
      o.tof.n_perspex = f->GetDouble("n_perspex", o.tof.n_perspex);
      o.tof.n_water = f->GetDouble("n_water", o.tof.n_water);
      Housing& h = o.thesis_housing;
      if (f->Has("air_gap_m") || f->Has("perspex_thickness_m")) h.present = true;
      h.air_gap_m = f->GetDouble("air_gap_m", h.air_gap_m);
      h.thickness_m = f->GetDouble("perspex_thickness_m", h.thickness_m);
      if (!(h.air_gap_m >= 0)) f->Child("air_gap_m").Fail("must be >= 0");
      if (!(h.thickness_m >= 0)) f->Child("perspex_thickness_m").Fail("must be >= 0");
    }
    if (auto r = t->Optional("refraction")) {
      o.refraction.horizontal_fov_deg =
          r->GetDouble("horizontal_fov_deg", o.refraction.horizontal_fov_deg);
      o.refraction.vertical_fov_deg =
          r->GetDouble("vertical_fov_deg", o.refraction.vertical_fov_deg);
      o.refraction.n_air = r->GetDouble("n_air", o.refraction.n_air);
      o.refraction.n_perspex = r->GetDouble("n_perspex", o.refraction.n_perspex);
      o.refraction.n_water = r->GetDouble("n_water", o.refraction.n_water);
    }
  }
  FusionOptions& f = o.fusion;
  if (auto n = root.Optional("fusion")) {
    f.track = n->GetBool("track", f.track);
    f.bilateral_filter = n->GetBool("bilateral_filter", f.bilateral_filter);
    f.raycast_level = static_cast<int>(n->GetInt("raycast_level", f.raycast_level));
    f.volume_centre_distance_m =
        n->GetDouble("volume_centre_distance_m", f.volume_centre_distance_m);
  }
  if (auto n = root.Optional("tsdf")) {
    f.tsdf.resolution = static_cast<int>(n->GetInt("resolution", f.tsdf.resolution));
    f.tsdf.voxels_per_m = n->GetDouble("voxels_per_m", f.tsdf.voxels_per_m);
    f.tsdf.truncation_m = n->GetDouble("truncation_m", f.tsdf.truncation_m);
    f.tsdf.max_weight =
        static_cast<float>(n->GetDouble("max_weight", static_cast<double>(f.tsdf.max_weight)));
  }
  if (auto n = root.Optional("bilateral")) {
    f.bilateral.radius_px = static_cast<int>(n->GetInt("radius_px", f.bilateral.radius_px));
    f.bilateral.sigma_space_px = n->GetDouble("sigma_space_px", f.bilateral.sigma_space_px);
    f.bilateral.sigma_range_m = n->GetDouble("sigma_range_m", f.bilateral.sigma_range_m);
  }
  if (auto n = root.Optional("pyramid")) {
    f.pyramid.levels = static_cast<int>(n->GetInt("levels", f.pyramid.levels));
    f.pyramid.block_range_m = n->GetDouble("block_range_m", f.pyramid.block_range_m);
  }
  if (auto n = root.Optional("icp")) {
    f.icp.levels = static_cast<int>(n->GetInt("levels", f.icp.levels));
    if (auto it = n->Optional("iterations")) {
      const auto v = it->AsDoubles(3);
      for (int i = 0; i < 3; ++i)
        f.icp.iterations[static_cast<std::size_t>(i)] =
            static_cast<int>(v[static_cast<std::size_t>(i)]);
    }
    f.icp.max_distance_m = n->GetDouble("max_distance_m", f.icp.max_distance_m);
    f.icp.max_angle_deg = n->GetDouble("max_angle_deg", f.icp.max_angle_deg);
    f.icp.min_inlier_fraction = n->GetDouble("min_inlier_fraction", f.icp.min_inlier_fraction);
    f.icp.max_residual_m = n->GetDouble("max_residual_m", f.icp.max_residual_m);
    f.icp.max_motion_m = n->GetDouble("max_motion_m", f.icp.max_motion_m);
    f.icp.max_rotation_deg = n->GetDouble("max_rotation_deg", f.icp.max_rotation_deg);
    f.icp.max_condition_number = n->GetDouble("max_condition_number", f.icp.max_condition_number);
    f.icp.convergence_m = n->GetDouble("convergence_m", f.icp.convergence_m);
  }
  if (auto n = root.Optional("output")) {
    o.cloud_pixel_stride =
        static_cast<int>(n->GetIntIn("cloud_pixel_stride", o.cloud_pixel_stride, 1, 64));
    o.write_obj = n->GetBool("obj", false);
    o.write_stl = n->GetBool("stl", false);
  }
  if (auto n = root.Optional("frames")) {
    o.first_frame = static_cast<int>(n->GetIntIn("first", 0, 0, 10000000));
    o.max_frames = static_cast<int>(n->GetIntIn("count", 0, 0, 10000000));
    o.frame_stride = static_cast<int>(n->GetIntIn("stride", 1, 1, 10000));
  }
  doc.RequireAllKeysRead();
  try {
    o.median.Check();
    o.tof.Check();
    o.refraction.Check();
    o.fusion.Check();
  } catch (const InputError& e) {
    throw InputError("--set", 0, "", e.what());
  }
  return o;
}

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void WriteCloudPly(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& points) {
  TriangleMesh cloud;
  cloud.vertices.reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud.vertices.push_back(p.cast<double>());
  WritePlyBinary(path, cloud);
}

std::string MeshAsObj(const TriangleMesh& m) {
  std::ostringstream s;
  s.precision(9);
  s << "# aquatof reconstruct, world frame, metres\n";
  for (const auto& v : m.vertices) s << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : m.triangles)
    s << "f " << t.x() + 1 << ' ' << t.y() + 1 << ' ' << t.z() + 1 << '\n';
  return s.str();
}

std::string MeshAsStl(const TriangleMesh& m) {
  std::string out(80, '\0');
  const std::string header = "aquatof reconstruct mesh, world frame, metres";
  std::copy(header.begin(), header.end(), out.begin());
  auto put = [&](const void* data, std::size_t n) {
    out.append(static_cast<const char*>(data), n);
  };
  const std::uint32_t count = static_cast<std::uint32_t>(m.triangles.size());
  put(&count, 4);
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[static_cast<std::size_t>(t.x())],
                          b = m.vertices[static_cast<std::size_t>(t.y())],
                          c = m.vertices[static_cast<std::size_t>(t.z())];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized().cast<float>();
    put(n.data(), 12);
    for (const Eigen::Vector3d& p : {a, b, c}) {
      const Eigen::Vector3f q = p.cast<float>();
      put(q.data(), 12);
    }
    const std::uint16_t attr = 0;
    put(&attr, 2);
  }
  return out;
}

}  // namespace

const std::vector<std::string>& PipelineNames() {
  static const std::vector<std::string> names = {"raw",    "calib", "median",
                                                 "thesis", "exact", "pinhole"};
  return names;
}

bool NeedsPinholeCalibration(const std::string& p) {
  return p == "calib" || p == "median" || p == "thesis" || p == "pinhole";
}

ReconstructSummary Reconstruct(const ReconstructJob& job,
                               const std::function<void(int, int)>& progress) {
  const auto& names = PipelineNames();
  if (std::find(names.begin(), names.end(), job.pipeline) == names.end())
    throw InputError(
        "--pipeline", 0, "",
        "unknown pipeline '" + job.pipeline + "' (raw, calib, median, thesis, exact, pinhole)");
  if (!job.force && std::filesystem::exists(job.out))
    throw InputError(job.out.string(), 0, "", "already exists; use --force to overwrite");
  const Dataset dataset = ReadDataset(job.dataset);
  const PipelineOptions opt = ParseOptions(job.overrides, dataset);
  const std::string& p = job.pipeline;
  const bool use_median = p == "median" || p == "thesis" || p == "exact" || p == "pinhole";
  const bool use_thesis = p == "thesis";
  const bool use_pinhole_tof = p == "pinhole";
  const bool refractive = p == "exact";

  // Stage 1, calibration: which camera model the rest of the pipeline assumes.
  std::optional<Calibration> calib;
  if (!job.calib.empty())
    calib = ReadCalibration(job.calib, dataset.intrinsics.width_px, dataset.intrinsics.height_px);
  if (NeedsPinholeCalibration(p) && !calib)
    throw InputError("--calib", 0, "",
                     "pipeline '" + p + "' needs a pinhole calibration (--calib CALIB.json)");
  if (calib && !refractive && calib->model != "pinhole")
    throw InputError(job.calib.string(), 0, "model",
                     "pipeline '" + p + "' needs a pinhole calibration");
  if (calib && refractive && calib->model != "refractive")
    throw InputError(job.calib.string(), 0, "model",
                     "pipeline 'exact' needs a refractive calibration");
  if (p == "raw") calib.reset();  // fusion only: the device's own intrinsics

  std::unique_ptr<RefractiveCamera> refractive_camera;
  std::unique_ptr<ProjectiveModel> model;
  std::unique_ptr<ExactCorrection> exact;
  std::unique_ptr<PinholeTofCorrection> pinhole_tof;
  if (refractive) {
    Intrinsics k = dataset.intrinsics;
    Housing housing = dataset.housing;
    if (calib) {
      // The calibrated housing in the dataset's housing frame (a calibration has no window).
      k = calib->intrinsics;
      housing = *calib->housing;
      housing.window_width_m = dataset.housing.window_width_m;
      housing.window_height_m = dataset.housing.window_height_m;
    }
    refractive_camera = std::make_unique<RefractiveCamera>(k, FlatPort(housing));
    exact = std::make_unique<ExactCorrection>(*refractive_camera);
    model = std::make_unique<RefractiveModel>(*refractive_camera);
  } else {
    model = std::make_unique<PinholeModel>(calib ? calib->intrinsics : dataset.intrinsics);
    if (use_pinhole_tof)
      pinhole_tof = std::make_unique<PinholeTofCorrection>(dataset.intrinsics,
                                                           FlatPort(dataset.housing), *model);
  }

  // Frames to process.
  std::vector<const DatasetFrame*> frames;
  for (std::size_t i = static_cast<std::size_t>(opt.first_frame); i < dataset.frames.size();
       i += static_cast<std::size_t>(opt.frame_stride)) {
    frames.push_back(&dataset.frames[i]);
    if (opt.max_frames > 0 && static_cast<int>(frames.size()) >= opt.max_frames) break;
  }
  if (frames.empty()) throw InputError("--set", 0, "frames", "no frames selected");
  if (!opt.fusion.track && !dataset.has_ground_truth_poses())
    throw InputError(job.dataset.string(), 0, "fusion.track",
                     "tracking is off but the dataset has no poses");
  const Rigid3 anchor = frames.front()->world_from_camera.value_or(Rigid3{});

  KinectFusion fusion(*model, opt.fusion, anchor);
  const int w = model->width(), h = model->height();
  std::vector<Eigen::Vector3f> cloud;
  json frame_stats = json::array();
  std::ostringstream trajectory;
  trajectory << "# estimated trajectory (world_from_camera), pipeline " << p << "\n"
             << "# timestamp tx ty tz qx qy qz qw\n";
  double ms_read = 0, ms_median = 0, ms_correct = 0, ms_fusion = 0;
  double ms_bilateral = 0, ms_pyramid = 0, ms_track = 0, ms_integrate = 0, ms_raycast = 0;
  int tracked = 0, resets = 0;
  const auto t_start = std::chrono::steady_clock::now();
  for (std::size_t n = 0; n < frames.size(); ++n) {
    const DatasetFrame& f = *frames[n];
    auto t0 = std::chrono::steady_clock::now();
    ImageU16 png = ReadDepthFrame(dataset, f);
    ms_read += Ms(t0);
    t0 = std::chrono::steady_clock::now();
    if (use_median) png = MedianFilter(png, opt.median);
    ms_median += Ms(t0);
    t0 = std::chrono::steady_clock::now();
    DepthMap depth = DepthFromPng(png, dataset.depth_scale);
    if (use_thesis)
      depth = ThesisRefractionCorrect(ThesisTofCorrect(depth, opt.tof, opt.thesis_housing),
                                      opt.refraction);
    if (use_pinhole_tof) depth = pinhole_tof->Correct(depth);
    RayDistanceImage distances;
    distances.width = w;
    distances.height = h;
    std::vector<Eigen::Vector3f> points;
    if (refractive)
      exact->Correct(depth, &distances.distance, &points);
    else
      BackProjectPinhole(*model, depth, &distances.distance, &points);
    ms_correct += Ms(t0);
    t0 = std::chrono::steady_clock::now();
    const FrameStats s = fusion.ProcessFrame(distances, f.index, f.world_from_camera);
    ms_fusion += Ms(t0);
    ms_bilateral += s.ms_bilateral;
    ms_pyramid += s.ms_pyramid;
    ms_track += s.ms_track;
    ms_integrate += s.ms_integrate;
    ms_raycast += s.ms_raycast;
    tracked += s.tracked;
    resets += s.reset;
    // The point cloud of this frame in the world frame, every cloud_pixel_stride-th pixel.
    const Eigen::Matrix3f r_wc = s.world_from_camera.rotation.toRotationMatrix().cast<float>();
    const Eigen::Vector3f t_wc = s.world_from_camera.translation.cast<float>();
    for (int v = 0; v < h; v += opt.cloud_pixel_stride)
      for (int u = 0; u < w; u += opt.cloud_pixel_stride) {
        const Eigen::Vector3f& q = points[static_cast<std::size_t>(v) * w + u];
        if (std::isfinite(q.x())) cloud.push_back(r_wc * q + t_wc);
      }
    const Eigen::Quaterniond& q = s.world_from_camera.rotation;
    char line[256];
    std::snprintf(line, sizeof(line), "%.6f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n",
                  f.timestamp_s, s.world_from_camera.translation.x(),
                  s.world_from_camera.translation.y(), s.world_from_camera.translation.z(), q.x(),
                  q.y(), q.z(), q.w());
    trajectory << line;
    frame_stats.push_back(
        {{"index", f.index},
         {"timestamp_s", f.timestamp_s},
         {"tracking",
          s.tracked ? "tracked" : (s.lost ? "lost" : (opt.fusion.track ? "first" : "given"))},
         {"reset", s.reset},
         {"reason", s.reason},
         {"icp_rms_m", s.icp_rms_m},
         {"icp_inliers", s.icp_inliers},
         {"icp_inlier_fraction", s.icp_inlier_fraction},
         {"icp_iterations", s.icp_iterations},
         {"ms",
          {{"bilateral", s.ms_bilateral},
           {"pyramid", s.ms_pyramid},
           {"track", s.ms_track},
           {"integrate", s.ms_integrate},
           {"raycast", s.ms_raycast}}}});
    if (progress) progress(static_cast<int>(n + 1), static_cast<int>(frames.size()));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const TriangleMesh mesh = fusion.volume().ExtractMesh();

  StagedDirectory dir(job.out, job.force);
  const std::filesystem::path& root = dir.staging();
  WritePlyBinary(root / "mesh.ply", mesh);
  if (opt.write_obj) WriteFileAtomic(root / "mesh.obj", MeshAsObj(mesh), false);
  if (opt.write_stl) WriteFileAtomic(root / "mesh.stl", MeshAsStl(mesh), false);
  WriteCloudPly(root / "cloud.ply", cloud);
  WriteFileAtomic(root / "trajectory.txt", trajectory.str(), false);
  const double nf = static_cast<double>(frames.size());
  json events = json::array();
  for (const FusionEvent& e : fusion.events())
    events.push_back({{"frame", e.frame}, {"what", e.what}});
  json stats = {{"format", "aquatof-recon-stats/1"},
                {"pipeline", p},
                {"frames", frames.size()},
                {"tracked", tracked},
                {"resets", resets},
                {"events", events},
                {"seconds", seconds},
                {"frames_per_s", nf / seconds},
                {"mesh_triangles", mesh.triangles.size()},
                {"ms_per_frame",
                 {{"read", ms_read / nf},
                  {"median", ms_median / nf},
                  {"correct", ms_correct / nf},
                  {"fusion", ms_fusion / nf},
                  {"bilateral", ms_bilateral / nf},
                  {"pyramid", ms_pyramid / nf},
                  {"track", ms_track / nf},
                  {"integrate", ms_integrate / nf},
                  {"raycast", ms_raycast / nf}}},
                {"per_frame", frame_stats}};
  WriteFileAtomic(root / "stats.json", stats.dump(2) + "\n", false);
  json config = {
      {"format", "aquatof-recon-config/1"},
      {"dataset", job.dataset.string()},
      {"pipeline", p},
      {"calib", job.calib.string()},
      {"overrides", job.overrides},
      {"generator", GeneratorJson()},
      {"stages",
       {{"median", use_median},
        {"thesis_tof", use_thesis},
        {"thesis_refraction", use_thesis},
        {"pinhole_tof", use_pinhole_tof},
        {"exact_inverse", refractive},
        {"model", refractive ? "refractive" : "pinhole"}}},
      {"median",
       {{"window", opt.median.window},
        {"method",
         opt.median.method == MedianFilterOptions::Method::kHistogram ? "histogram" : "sort"}}},
      {"thesis",
       {{"tof",
         {{"n_air", opt.tof.n_air},
          {"n_perspex", opt.tof.n_perspex},
          {"n_water", opt.tof.n_water},
          {"air_gap_m", opt.thesis_housing.air_gap_m},
          {"perspex_thickness_m", opt.thesis_housing.thickness_m}}},
        {"refraction",
         {{"horizontal_fov_deg", opt.refraction.horizontal_fov_deg},
          {"vertical_fov_deg", opt.refraction.vertical_fov_deg},
          {"n_air", opt.refraction.n_air},
          {"n_perspex", opt.refraction.n_perspex},
          {"n_water", opt.refraction.n_water}}}}},
      {"tsdf",
       {{"resolution", opt.fusion.tsdf.resolution},
        {"voxels_per_m", opt.fusion.tsdf.voxels_per_m},
        {"truncation_m", fusion.volume().truncation_m()},
        {"max_weight", opt.fusion.tsdf.max_weight},
        {"origin_m",
         {fusion.volume().options().origin_m.x(), fusion.volume().options().origin_m.y(),
          fusion.volume().options().origin_m.z()}}}},
      {"fusion", {{"track", opt.fusion.track}, {"bilateral_filter", opt.fusion.bilateral_filter}}},
      {"icp",
       {{"levels", opt.fusion.icp.levels},
        {"max_distance_m", opt.fusion.icp.max_distance_m},
        {"max_angle_deg", opt.fusion.icp.max_angle_deg}}}};
  WriteFileAtomic(root / "config.json", config.dump(2) + "\n", false);
  dir.Commit();

  ReconstructSummary summary;
  summary.frames = static_cast<int>(frames.size());
  summary.tracked = tracked;
  summary.resets = resets;
  summary.seconds = seconds;
  summary.frames_per_second = nf / seconds;
  summary.mesh_triangles = mesh.triangles.size();
  summary.out = job.out;
  return summary;
}

}  // namespace aquatof
