// End to end on scenes/pool_wall.yaml: render, calibrate the thesis's way (an under-water
// pinhole from board corners at the working distance), reconstruct with raw, thesis and exact,
// and score the meshes against the known wall plane.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <string>

#include "aquatof/calibration/pinhole.h"
#include "aquatof/core/calibration_file.h"
#include "aquatof/core/dataset.h"
#include "aquatof/core/fs.h"
#include "aquatof/core/mesh.h"
#include "aquatof/recon/pipeline.h"
#include "aquatof/sim/builtin_assets.h"
#include "aquatof/sim/dataset_writer.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::TempDir;

struct PlaneScore {
  double mean_abs_m = 0;  // distance of the mesh vertices to the true wall plane
  double flatness_m = 0;  // RMS distance to the vertices' own best-fit plane
  std::size_t vertices = 0;
};

// Oracle geometry: the wall of scenes/pool_wall.yaml is the plane z = 0.5 m of the world frame.
PlaneScore ScoreAgainstWall(const TriangleMesh& mesh) {
  PlaneScore s;
  s.vertices = mesh.vertices.size();
  if (mesh.vertices.empty()) return s;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) {
    s.mean_abs_m += std::abs(v.z() - 0.5);
    mean += v;
  }
  s.mean_abs_m /= static_cast<double>(mesh.vertices.size());
  mean /= static_cast<double>(mesh.vertices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& v : mesh.vertices) cov += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);
  double ss = 0;
  for (const auto& v : mesh.vertices) ss += std::pow(normal.dot(v - mean), 2);
  s.flatness_m = std::sqrt(ss / static_cast<double>(mesh.vertices.size()));
  return s;
}

TEST(EndToEnd, PoolWallErrorFallsRawThesisExact) {
  TempDir tmp;
  RenderJob render;
  render.scene_file = std::filesystem::path(AQUATOF_SOURCE_DIR) / "scenes" / "pool_wall.yaml";
  render.out = tmp.path() / "pool";
  render.frames = 12;
  RenderDataset(render);
  const Dataset dataset = ReadDataset(render.out);

  // The thesis's calibration: a pinhole fitted under water to board corners at ~0.5 m (its
  // Table 4.2). The corners are exact projections through the true housing.
  const RefractiveCamera truth_camera(dataset.intrinsics, FlatPort(dataset.housing));
  const std::vector<BoardView> views = SyntheticBoardViews(truth_camera, CheckerboardInnerCorners(),
                                                           CalibrationBoardPoses(0.5, 25, 20));
  const Calibration pinhole = CalibratePinhole(views, 512, 424, {});
  WriteCalibration(tmp.path() / "pinhole.json", pinhole, false);
  RecordProperty("underwater_fx_px", std::to_string(pinhole.intrinsics.fx_px));
  EXPECT_NEAR(pinhole.intrinsics.fx_px / dataset.intrinsics.fx_px, 1.33, 0.03);  // Table 4.2 effect

  auto run = [&](const std::string& pipeline, const std::filesystem::path& calib) {
    ReconstructJob job;
    job.dataset = render.out;
    job.pipeline = pipeline;
    job.out = tmp.path() / ("recon_" + pipeline);
    job.calib = calib;
    Reconstruct(job);
    const PlaneScore s = ScoreAgainstWall(ReadPly(job.out / "mesh.ply"));
    RecordProperty(pipeline + "_mean_abs_mm", std::to_string(1e3 * s.mean_abs_m));
    RecordProperty(pipeline + "_flatness_mm", std::to_string(1e3 * s.flatness_m));
    EXPECT_GT(s.vertices, 10000u) << pipeline;
    return s;
  };
  const PlaneScore raw = run("raw", {});
  const PlaneScore thesis = run("thesis", tmp.path() / "pinhole.json");
  const PlaneScore exact = run("exact", {});
  EXPECT_GT(raw.mean_abs_m, thesis.mean_abs_m);
  EXPECT_GT(thesis.mean_abs_m, exact.mean_abs_m);
  EXPECT_LT(exact.mean_abs_m, 1.5e-3);
  EXPECT_GT(raw.flatness_m, thesis.flatness_m);
  EXPECT_GT(thesis.flatness_m, exact.flatness_m);

  // Reproducible to the byte (the calibration is a function of the views alone; the tracking
  // amplifies any last-digit difference into another mesh): the calibration again in this
  // process, and the thesis pipeline with it, give the same files.
  WriteCalibration(tmp.path() / "pinhole_again.json", CalibratePinhole(views, 512, 424, {}), false);
  EXPECT_EQ(ReadFile(tmp.path() / "pinhole_again.json"), ReadFile(tmp.path() / "pinhole.json"));
  ReconstructJob again;
  again.dataset = render.out;
  again.pipeline = "thesis";
  again.out = tmp.path() / "recon_thesis_again";
  again.calib = tmp.path() / "pinhole_again.json";
  Reconstruct(again);
  const std::string mesh = ReadFile(tmp.path() / "recon_thesis" / "mesh.ply");
  EXPECT_TRUE(ReadFile(again.out / "mesh.ply") == mesh);
  EXPECT_EQ(ReadFile(again.out / "trajectory.txt"),
            ReadFile(tmp.path() / "recon_thesis" / "trajectory.txt"));
  // For comparing separate runs: a hash of the thesis mesh.
  RecordProperty("thesis_mesh_hash", std::to_string(std::hash<std::string>{}(mesh)));
}

}  // namespace
}  // namespace aquatof
