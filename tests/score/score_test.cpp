// The scorer (score/score.h) on analytic cases: every expected value is a closed form of the
// constructed geometry (named in each test), or a bound derived from it.
#include "aquatof/score/score.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/core/rng.h"
#include "aquatof/score/coloured_ply.h"
#include "aquatof/score/score_job.h"
#include "common/test_util.h"
#include "score_test_util.h"

namespace aquatof {
namespace {

using score_test::Box;
using score_test::Icosphere;
using score_test::PointSet;
using score_test::Rectangle;
using score_test::SampleBoxSurface;
using score_test::UnitFromUniforms;
using score_test::Wedge;
using testing::ErrorOf;
using testing::ReadText;

ScoreOptions FewSamples() {
  ScoreOptions options;
  options.truth_samples = 1000;  // completeness is not what these tests look at
  return options;
}

// --- Plane: exact statistics --------------------------------------------------------------------

// 21 points above and below the square |x|, |y| <= 1 at the signed offsets d_k = (k - 4) mm,
// k = 0..20, at distinct positions well inside it (the closest point is the foot of the
// perpendicular, so the signed distance is z exactly). Closed forms over the 21 integers -4..16 mm:
//   mean 6 mm; population variance (21^2 - 1) / 12 = 110/3 mm^2; rms^2 = 110/3 + 36 mm^2;
//   |d| sorted: 0,1,1,2,2,3,3,4,4,5,6,...,16, so the median (rank 10) is 6 mm and p95 (rank
//   0.95 * 20 = 19) is 15 mm; max 16 mm; mean |d| = (1+2+3+4 + 0+1+...+16) / 21 = 146/21 mm;
//   precision at tau 5.5 mm: the 10 points with |d| <= 5 mm, 10/21.
TEST(ScorePlane, StatisticsOfKnownOffsetsAreExact) {
  const TriangleMesh truth = Rectangle(-1, 1, -1, 1);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k <= 20; ++k) {
    points.push_back({-0.5 + 0.05 * k, 0.3 - 0.02 * k, 0.001 * (k - 4)});
  }
  ScoreOptions options = FewSamples();
  options.tau_m = 0.0055;
  const ScoreResult r = Score(PointSet(points), truth, options);
  const double mm = 1e-3;
  const double tol = 1e-15;
  EXPECT_EQ(r.n_points, 21u);
  EXPECT_NEAR(r.mean_m, 6 * mm, tol);
  EXPECT_NEAR(r.mean_abs_m, 146.0 / 21.0 * mm, tol);
  EXPECT_NEAR(r.std_m, std::sqrt(110.0 / 3.0) * mm, tol);
  EXPECT_NEAR(r.rms_m, std::sqrt(110.0 / 3.0 + 36.0) * mm, tol);
  EXPECT_NEAR(r.median_abs_m, 6 * mm, tol);
  EXPECT_NEAR(r.p95_abs_m, 15 * mm, tol);
  EXPECT_NEAR(r.max_abs_m, 16 * mm, tol);
  EXPECT_DOUBLE_EQ(r.precision, 10.0 / 21.0);
  EXPECT_EQ(r.outlier_fraction, 0.0);
  EXPECT_EQ(r.align, "none");
  EXPECT_TRUE(r.transform.isIdentity(0));
  ASSERT_EQ(r.signed_distances.size(), 21u);
  for (int k = 0; k <= 20; ++k) {
    EXPECT_NEAR(r.signed_distances[static_cast<std::size_t>(k)], 0.001 * (k - 4), tol) << k;
  }
}

// The same 21 points plus one 0.5 m above the plane, beyond max_distance_m 0.1: left out of the
// statistics (which stay the closed forms above), counted in max_abs_m (the Hausdorff distance)
// and in outlier_fraction 1/22; precision 10/22.
TEST(ScorePlane, OutliersAreLeftOutOfTheStatisticsButNotOfTheMaximum) {
  const TriangleMesh truth = Rectangle(-1, 1, -1, 1);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k <= 20; ++k) points.push_back({-0.5 + 0.05 * k, 0.3, 0.001 * (k - 4)});
  points.push_back({0.1, 0.1, 0.5});
  ScoreOptions options = FewSamples();
  options.tau_m = 0.0055;
  const ScoreResult r = Score(PointSet(points), truth, options);
  EXPECT_EQ(r.n_points, 22u);
  EXPECT_NEAR(r.mean_m, 0.006, 1e-15);
  EXPECT_NEAR(r.p95_abs_m, 0.015, 1e-15);
  EXPECT_NEAR(r.max_abs_m, 0.5, 1e-15);
  EXPECT_DOUBLE_EQ(r.outlier_fraction, 1.0 / 22.0);
  EXPECT_DOUBLE_EQ(r.precision, 10.0 / 22.0);
}

// No reconstruction point: not an error; the statistics are NaN (null in the JSON) and the
// coverage figures 0.
TEST(ScorePlane, EmptyReconstructionGivesNaNStatisticsAndZeroCoverage) {
  const ScoreResult r = Score(TriangleMesh{}, Rectangle(-1, 1, -1, 1), FewSamples());
  EXPECT_EQ(r.n_points, 0u);
  EXPECT_TRUE(std::isnan(r.mean_m));
  EXPECT_TRUE(std::isnan(r.max_abs_m));
  EXPECT_EQ(r.completeness, 0.0);
  EXPECT_EQ(r.fscore, 0.0);
  const nlohmann::json j = nlohmann::json::parse(ScoreJson(r));
  EXPECT_TRUE(j.at("mean_m").is_null());
  EXPECT_EQ(j.at("n_points"), 0);
}

// --- Sphere: the tessellation bound ------------------------------------------------------------

// Truth: an icosphere of radius R (level 3, 1280 faces), all vertices on the sphere, so the
// polyhedron is convex, inside the ball of radius R and outside the ball of radius
// h_min = min over faces of the distance of the face's plane from the centre. With
// e = R - h_min (computed from the mesh), a point at radius rho = R + d is at a distance from the
// polyhedron in [d, d + e] when d > 0 (outside: positive) and in [|d| - e, |d|] when d < 0 and
// rho < h_min (inside: negative). e is about R (1 - cos 4.6 deg) = 0.3 mm here.
TEST(ScoreSphere, DistancesAreWithinTheTessellationBound) {
  const double radius = 0.1;
  const TriangleMesh truth = Icosphere(radius, 3);
  ASSERT_EQ(truth.triangles.size(), 1280u);
  const double e = score_test::TessellationError(truth, radius);
  const double h_min = radius - e;
  ASSERT_GT(e, 1e-4);
  ASSERT_LT(e, 5e-4);

  const std::vector<double> offsets = {-0.02, -0.005, -0.002, 0.001, 0.002, 0.005, 0.02, 0.05};
  const RandomStream random(7);
  std::vector<Eigen::Vector3d> points;
  std::vector<double> expected;
  for (int i = 0; i < 400; ++i) {
    const double d = offsets[static_cast<std::size_t>(i) % offsets.size()];
    const Eigen::Vector3d u =
        UnitFromUniforms(random.Uniform(2 * static_cast<std::uint64_t>(i)),
                         random.Uniform(2 * static_cast<std::uint64_t>(i) + 1));
    points.push_back((radius + d) * u);
    expected.push_back(d);
  }
  const ScoreResult r = Score(PointSet(points), truth, FewSamples());
  const double slack = 1e-12;
  double mean_expected = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = expected[i];
    const double got = r.signed_distances[i];
    if (d > 0) {
      EXPECT_GE(got, d - slack) << i;
      EXPECT_LE(got, d + e + slack) << i;
    } else {
      ASSERT_LT(radius + d, h_min);
      EXPECT_LE(got, d + e + slack) << i;  // -(|d| - e)
      EXPECT_GE(got, d - slack) << i;      // -|d|
    }
    mean_expected += d;
  }
  mean_expected /= static_cast<double>(points.size());
  EXPECT_GE(r.mean_m, mean_expected - slack);
  EXPECT_LE(r.mean_m, mean_expected + e + slack);
}

// --- Box: signs at faces, edges and corners ----------------------------------------------------

// Truth: the box |x| <= 0.1, |y| <= 0.2, |z| <= 0.3 with per-face vertices (welded by position for
// the pseudonormals). Expected signed distances by the geometry of the box: beyond a face the
// offset along its normal; beyond an edge the Euclidean distance to the edge line; beyond a
// corner the distance to the corner; inside, minus the distance to the nearest face plane.
TEST(ScoreBox, SignsAndDistancesAtFacesEdgesAndCorners) {
  const Eigen::Vector3d h(0.1, 0.2, 0.3);
  const TriangleMesh truth = Box(h);
  struct Case {
    Eigen::Vector3d point;
    double expected;
    const char* what;
  };
  const std::vector<Case> cases = {
      {{0.1 + 0.004, 0.05, -0.07}, 0.004, "beyond the +x face"},
      {{0.01, -0.2 - 0.003, 0.1}, 0.003, "beyond the -y face"},
      {{-0.02, 0.03, 0.3 + 0.01}, 0.01, "beyond the +z face"},
      {{0.1 + 0.002, 0.2 * 0.5, 0.3 * 0.5}, 0.002, "beyond +x, over its triangles' diagonal"},
      {{0.1 - 0.004, 0.05, -0.07}, -0.004, "inside, under the +x face"},
      {{0.01, 0.02, -0.3 + 0.006}, -0.006, "inside, over the -z face"},
      {{0.1 + 0.003, 0.2 + 0.004, 0.05}, 0.005, "beyond the +x+y edge"},
      {{-0.1 - 0.006, 0.1, -0.3 - 0.008}, 0.01, "beyond the -x-z edge"},
      {{0.1 + 0.002, -0.2 - 0.003, 0.3 + 0.006}, 0.007, "beyond the +x-y+z corner"},
      {{-0.1 - 0.001, -0.2 - 0.001, -0.3 - 0.001}, std::sqrt(3.0) * 0.001, "beyond -x-y-z"},
      {{0.1 - 0.001, 0.2 - 0.002, 0.3 - 0.003}, -0.001, "inside the +x+y+z corner"},
      {{-0.1 + 0.002, 0.2 - 0.002, 0.0}, -0.002, "inside, equidistant from two faces"},
      {{0.1, 0.2, 0.3}, 0.0, "on the corner"},
  };
  std::vector<Eigen::Vector3d> points;
  for (const Case& c : cases) points.push_back(c.point);
  const ScoreResult r = Score(PointSet(points), truth, FewSamples());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_NEAR(r.signed_distances[i], cases[i].expected, 1e-12) << cases[i].what;
  }
}

// Truth: a prism whose two long faces meet at a 11.4 deg edge along y (score_test_util.h Wedge),
// so their normals are ~169 deg apart. Points just beyond that edge are outside (the convex
// solid's plane inequalities say so) and must be positive, at the Euclidean distance to the edge;
// the sign of (p - closest) . n with the normal of either face alone is negative for one of the
// two mirror points (a test of the edge pseudonormal). A point inside near the edge is negative,
// at its distance to the nearer face's plane.
TEST(ScoreBox, PseudonormalsSignPointsBeyondASharpEdge) {
  const double length = 0.1, spread = 0.01;
  const TriangleMesh truth = Wedge(length, spread, 0.05);
  const std::vector<Eigen::Vector3d> points = {
      {-0.005, 0.0, 0.002}, {-0.005, 0.0, -0.002}, {-0.005, 0.01, 0.0}, {0.05, 0.0, 0.001}};
  // The faces' plane through the edge: normal (-spread, 0, +-length) / |.|.
  const double norm = std::hypot(spread, length);
  const double inside = (length * 0.001 - spread * 0.05) / norm;  // distance to the upper face
  const ScoreResult r = Score(PointSet(points), truth, FewSamples());
  EXPECT_NEAR(r.signed_distances[0], std::hypot(0.005, 0.002), 1e-12);
  EXPECT_NEAR(r.signed_distances[1], std::hypot(0.005, 0.002), 1e-12);
  EXPECT_NEAR(r.signed_distances[2], 0.005, 1e-12);
  EXPECT_NEAR(r.signed_distances[3], inside, 1e-12);
  EXPECT_LT(inside, 0);
}

// A non-planar truth has no flatness figures.
TEST(ScoreBox, NoFlatnessForANonPlanarTruth) {
  const ScoreResult r =
      Score(PointSet({{0.1, 0, 0}, {0, 0.2, 0}, {0, 0, 0.3}}), Box({0.1, 0.2, 0.3}), FewSamples());
  EXPECT_FALSE(r.flatness_rms_m.has_value());
  EXPECT_FALSE(r.plane_rms_m.has_value());
  EXPECT_FALSE(nlohmann::json::parse(ScoreJson(r)).contains("flatness_rms_m"));
}

// --- Completeness, precision, F-score ----------------------------------------------------------

// Truth: the unit square [0, 1]^2 (area 1). Reconstruction: a 2 mm grid of points covering
// [0, 0.5] x [0, 1] exactly (every point of that half within sqrt(2) mm < tau of a grid point),
// plus a 10 mm grid over [0.6, 1] x [0, 1] lifted 20 mm off the plane (beyond tau: they neither
// count for precision nor cover the truth). Closed forms: precision = n_on / (n_on + n_off)
// exactly; completeness = the area within tau of the covered half = 0.5 + tau (the scalloping of
// the discs of radius tau round grid points 2 mm apart removes < 1e-4 of area), estimated from
// N = 10^6 uniform samples: binomial sigma sqrt(p (1 - p) / N) = 5e-4, limit 4 sigma + 1e-4.
TEST(ScoreCoverage, CompletenessPrecisionAndFScoreOfAHalfCoveredSquare) {
  const TriangleMesh truth = Rectangle(0, 1, 0, 1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= 250; ++i)
    for (int j = 0; j <= 500; ++j) points.push_back({0.002 * i, 0.002 * j, 0});
  const std::size_t n_on = points.size();
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 100; ++j) points.push_back({0.6 + 0.01 * i, 0.01 * j, 0.02});
  const std::size_t n_off = points.size() - n_on;
  ScoreOptions options;
  options.tau_m = 0.005;
  options.truth_samples = 1000000;
  const ScoreResult r = Score(PointSet(points), truth, options);
  const double expected_precision = static_cast<double>(n_on) / static_cast<double>(n_on + n_off);
  const double expected_completeness = 0.5 + options.tau_m;
  const double limit = 4 * std::sqrt(0.25 / 1e6) + 1e-4;
  EXPECT_DOUBLE_EQ(r.precision, expected_precision);
  EXPECT_NEAR(r.completeness, expected_completeness, limit);
  EXPECT_DOUBLE_EQ(r.fscore, 2 * r.precision * r.completeness / (r.precision + r.completeness));
  EXPECT_EQ(r.tau_m, 0.005);
}

// The same construction at a tenth of the size as a MESH: truth [0, 0.1]^2, reconstruction the
// half [0, 0.05] x [0, 0.1] triangulated on a 2 mm grid (2500 triangles, each smaller than the
// tau ball, so a triangle entirely inside a sample's ball must count). Completeness is measured to
// its surface: the area fraction (0.05 + tau) / 0.1 = 0.55, binomial limit 4 sqrt(p (1 - p) / N)
// with N = 10^6; its vertices are on the truth: precision 1.
TEST(ScoreCoverage, CompletenessOfAMeshIsMeasuredToItsSurface) {
  const TriangleMesh truth = Rectangle(0, 0.1, 0, 0.1);
  TriangleMesh recon;
  const int nx = 25, ny = 50;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) recon.vertices.push_back({0.002 * i, 0.002 * j, 0});
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i;
      recon.triangles.push_back({a, a + 1, a + nx + 2});
      recon.triangles.push_back({a, a + nx + 2, a + nx + 1});
    }
  ScoreOptions options;
  options.tau_m = 0.005;
  options.truth_samples = 1000000;
  const ScoreResult r = Score(recon, truth, options);
  EXPECT_EQ(r.precision, 1.0);
  EXPECT_NEAR(r.completeness, 0.55, 4 * std::sqrt(0.55 * 0.45 / 1e6));
  EXPECT_DOUBLE_EQ(r.fscore, 2 * r.completeness / (1 + r.completeness));
}

// A reconstruction of ONE small triangle (legs of 1 mm) in the middle of the truth square
// [0, 0.1]^2: the truth samples within tau of it fill the plane region within tau of a triangle,
// of area A + P tau + pi tau^2 (Steiner's formula: area, perimeter), a fraction of 0.00961 of the
// square; binomial limit 4 sigma with N = 10^6. Every covering sample has the whole triangle
// inside its tau ball (a case a sphere-surface intersection test misses).
TEST(ScoreCoverage, ATriangleInsideTheTauBallCovers) {
  const TriangleMesh truth = Rectangle(0, 0.1, 0, 0.1);
  TriangleMesh recon;
  recon.vertices = {{0.05, 0.05, 0}, {0.051, 0.05, 0}, {0.05, 0.051, 0}};
  recon.triangles = {{0, 1, 2}};
  ScoreOptions options;
  options.tau_m = 0.005;
  options.truth_samples = 1000000;
  const ScoreResult r = Score(recon, truth, options);
  const double tau = options.tau_m;
  const double area = 0.5e-6 + (2 + std::sqrt(2.0)) * 1e-3 * tau + score_test::kPi * tau * tau;
  const double p = area / 0.01;
  EXPECT_NEAR(r.completeness, p, 4 * std::sqrt(p * (1 - p) / 1e6));
}

// A reconstruction entirely beyond tau: precision, completeness and F-score are 0 (F's 0/0 case).
TEST(ScoreCoverage, NothingWithinTauGivesZeroFScore) {
  const ScoreResult r =
      Score(PointSet({{0.5, 0.5, 0.05}, {0.2, 0.2, -0.05}}), Rectangle(0, 1, 0, 1), FewSamples());
  EXPECT_EQ(r.precision, 0.0);
  EXPECT_EQ(r.completeness, 0.0);
  EXPECT_EQ(r.fscore, 0.0);
}

// --- ICP alignment -----------------------------------------------------------------------------

// The rotation angle (radians) and translation (metres) of the residual transform
// truth_from_recon * recon_from_truth: identity when ICP recovered the known motion.
struct PoseError {
  double angle_rad;
  double translation_m;
};
PoseError Residual(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& recon_from_truth) {
  const Eigen::Matrix4d e = estimate * recon_from_truth;
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(e.topLeftCorner<3, 3>()));
  return {std::abs(aa.angle()), e.topRightCorner<3, 1>().norm()};
}

Eigen::Matrix4d KnownMotion() {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(2.0 * score_test::kPi / 180.0, Eigen::Vector3d(1, 2, 3).normalized())
          .toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(0.004, -0.003, 0.005);
  return m;
}

// Truth: the box of half extents (0.1, 0.15, 0.2) (all 6 degrees of freedom constrained).
// Reconstruction: 30000 exact samples of its surface moved by a known motion (2 deg about
// (1, 2, 3), 7.1 mm). Exact data: the true pose is the fixed point where every residual is 0,
// so ICP must return the inverse motion to the convergence threshold (1e-9 m per step): limits
// 1e-7 rad and 1e-7 m; the distances after alignment are then ~0.
TEST(ScoreIcp, RecoversAKnownRigidMotionFromExactData) {
  const Eigen::Vector3d h(0.1, 0.15, 0.2);
  const Eigen::Matrix4d motion = KnownMotion();
  std::vector<Eigen::Vector3d> points = SampleBoxSurface(h, 30000, 11);
  for (Eigen::Vector3d& p : points) {
    p = motion.topLeftCorner<3, 3>() * p + motion.topRightCorner<3, 1>();
  }
  ScoreOptions options = FewSamples();
  options.align = ScoreOptions::Align::kIcp;
  const ScoreResult none = Score(PointSet(points), Box(h), FewSamples());
  const ScoreResult r = Score(PointSet(points), Box(h), options);
  const PoseError error = Residual(r.transform, motion);
  EXPECT_LT(error.angle_rad, 1e-7);
  EXPECT_LT(error.translation_m, 1e-7);
  EXPECT_TRUE(r.icp_converged);
  EXPECT_GT(r.icp_iterations, 1);
  EXPECT_EQ(r.align, "icp");
  EXPECT_LT(r.max_abs_m, 1e-6);
  EXPECT_GT(none.mean_abs_m, 1e-3);  // without alignment the motion shows
  const nlohmann::json j = nlohmann::json::parse(ScoreJson(r));
  EXPECT_EQ(j.at("align"), "icp");
  EXPECT_TRUE(j.at("icp_converged").get<bool>());
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col)
      EXPECT_DOUBLE_EQ(j.at("transform").at(row).at(col).get<double>(), r.transform(row, col));
}

// The same with isotropic Gaussian noise sigma = 1 mm on every point. Least squares over
// N = 30000 points: each translation component is fixed by the ~N/3 points of the faces normal to
// it, sigma_t ~ sigma / sqrt(N / 3) = 10 um; the rotation by lever arms of ~0.15 m,
// sigma_r ~ sigma / (0.15 m sqrt(N / 3)) = 7e-5 rad. Limits 5 sigma: 50 um and 3.5e-4 rad (the
// initial error is 7.1 mm and 0.035 rad).
TEST(ScoreIcp, RecoversAKnownRigidMotionWithinTheNoiseBound) {
  const Eigen::Vector3d h(0.1, 0.15, 0.2);
  const Eigen::Matrix4d motion = KnownMotion();
  std::vector<Eigen::Vector3d> points = SampleBoxSurface(h, 30000, 12);
  const RandomStream noise(13);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d n(noise.Normal(3 * i), noise.Normal(3 * i + 1), noise.Normal(3 * i + 2));
    points[i] =
        motion.topLeftCorner<3, 3>() * (points[i] + 0.001 * n) + motion.topRightCorner<3, 1>();
  }
  ScoreOptions options = FewSamples();
  options.align = ScoreOptions::Align::kIcp;
  const ScoreResult r = Score(PointSet(points), Box(h), options);
  const PoseError error = Residual(r.transform, motion);
  EXPECT_LT(error.angle_rad, 3.5e-4);
  EXPECT_LT(error.translation_m, 5e-5);
}

// --- Flatness ----------------------------------------------------------------------------------

// Truth: the plane z = 0 (planar). Reconstruction: a 20 x 20 grid on the tilted plane
// z = 0.01 + 0.1 x, each point moved along that plane's normal n by +-delta in a checkerboard.
// The checkerboard sums to zero against 1, x and y (even counts per row and column), so the
// points' least-squares plane is the tilted plane and their RMS distance to it (flatness) is
// delta exactly; plane_rms_m is the RMS of the points' z (their distance to the truth plane).
TEST(ScoreFlatness, FlatnessAndPlaneRmsOfATiltedCheckerboard) {
  const double delta = 0.001, slope = 0.1, height = 0.01;
  const Eigen::Vector3d n = Eigen::Vector3d(-slope, 0, 1).normalized();
  std::vector<Eigen::Vector3d> points;
  double sum_z2 = 0, sum_z = 0;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const double x = -0.2 + 0.02 * i, y = -0.15 + 0.015 * j;
      const double sign = (i + j) % 2 == 0 ? 1.0 : -1.0;
      const Eigen::Vector3d p = Eigen::Vector3d(x, y, height + slope * x) + sign * delta * n;
      points.push_back(p);
      sum_z2 += p.z() * p.z();
      sum_z += p.z();
    }
  const ScoreResult r = Score(PointSet(points), Rectangle(-1, 1, -1, 1), FewSamples());
  ASSERT_TRUE(r.flatness_rms_m.has_value());
  ASSERT_TRUE(r.plane_rms_m.has_value());
  EXPECT_NEAR(*r.flatness_rms_m, delta, 1e-12);
  EXPECT_NEAR(*r.plane_rms_m, std::sqrt(sum_z2 / 400.0), 1e-12);
  EXPECT_NEAR(r.mean_m, sum_z / 400.0, 1e-12);
  const nlohmann::json j = nlohmann::json::parse(ScoreJson(r));
  EXPECT_NEAR(j.at("flatness_rms_m").get<double>(), delta, 1e-12);
}

// --- Heatmap and histogram ---------------------------------------------------------------------

// The documented anchors (score.h): -s blue, -s/2 cyan, 0 green, +s/2 yellow, +s red, clamped
// beyond, linear between (s/4: 255 * 0.5 = 127.5 rounds to 128), NaN black.
TEST(ScoreHeatmap, ColoursAtTheDocumentedAnchors) {
  using C = Eigen::Matrix<unsigned char, 3, 1>;
  const double s = 0.02;
  EXPECT_EQ(HeatmapColour(-s, s), C(0, 0, 255));
  EXPECT_EQ(HeatmapColour(-0.5 * s, s), C(0, 255, 255));
  EXPECT_EQ(HeatmapColour(0, s), C(0, 255, 0));
  EXPECT_EQ(HeatmapColour(0.5 * s, s), C(255, 255, 0));
  EXPECT_EQ(HeatmapColour(s, s), C(255, 0, 0));
  EXPECT_EQ(HeatmapColour(10 * s, s), C(255, 0, 0));
  EXPECT_EQ(HeatmapColour(-10 * s, s), C(0, 0, 255));
  EXPECT_EQ(HeatmapColour(0.25 * s, s), C(128, 255, 0));
  EXPECT_EQ(HeatmapColour(-0.75 * s, s), C(0, 128, 255));
  EXPECT_EQ(HeatmapColour(std::numeric_limits<double>::quiet_NaN(), s), C(0, 0, 0));
}

// The heatmap PLY round-trips: ReadPly gives the geometry back exactly (doubles), and
// ReadColouredPly the colours HeatmapColour gives for each vertex's distance.
TEST(ScoreHeatmap, PlyRoundTripsGeometryAndColours) {
  testing::TempDir tmp;
  const TriangleMesh mesh = Icosphere(0.05, 1);
  std::vector<double> d;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    d.push_back(-0.03 + 0.06 * static_cast<double>(i) / static_cast<double>(mesh.vertices.size()));
  }
  const std::filesystem::path path = tmp.path() / "heat.ply";
  WriteHeatmapPly(path, mesh, d, 0.02);
  const ColouredMesh back = ReadColouredPly(path);
  ASSERT_EQ(back.mesh.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(back.colours.size(), mesh.vertices.size());
  EXPECT_EQ(back.mesh.triangles, mesh.triangles);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_EQ(back.mesh.vertices[i], mesh.vertices[i]);
    EXPECT_EQ(back.colours[i], HeatmapColour(d[i], 0.02)) << i;
  }
  EXPECT_EQ(ReadPly(path).vertices, mesh.vertices);
  EXPECT_NE(ErrorOf([&] { WriteHeatmapPly(path, mesh, {0.0}, 0.02); }), "no error");
  EXPECT_NE(ErrorOf([&] { WriteHeatmapPly(path, mesh, d, 0.0); }).find("saturation_m"),
            std::string::npos);
}

// An ASCII PLY with float colours in [0, 1] and an element before the vertices: the channels are
// scaled by 255 and rounded (0.5 -> 128); a file with only red is an InputError.
TEST(ScoreHeatmap, ColouredPlyReaderHandlesAsciiAndFloatColours) {
  testing::TempDir tmp;
  const std::filesystem::path path = tmp.path() / "c.ply";
  testing::WriteText(path,
                     "ply\nformat ascii 1.0\nelement camera 1\nproperty float f\n"
                     "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                     "property float red\nproperty float green\nproperty float blue\n"
                     "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                     "7\n0 0 0 1 0 0.5\n1 0 0 0 1 0\n0 1 0 0 0 1\n3 0 1 2\n");
  const ColouredMesh m = ReadColouredPly(path);
  ASSERT_EQ(m.colours.size(), 3u);
  EXPECT_EQ(m.colours[0], Rgb8(255, 0, 128));
  EXPECT_EQ(m.colours[1], Rgb8(0, 255, 0));
  EXPECT_EQ(m.colours[2], Rgb8(0, 0, 255));
  EXPECT_EQ(m.mesh.triangles.size(), 1u);
  testing::WriteText(path,
                     "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                     "property float y\nproperty float z\nproperty uchar red\nend_header\n"
                     "0 0 0 9\n");
  EXPECT_NE(ErrorOf([&] { ReadColouredPly(path); }).find("colour"), std::string::npos);
}

// Bins of 0.25 over [-1, 1] (8 bins; every boundary exact in binary): -1 and -0.9 in the first
// bin, -0.75 in the second ([low, high)), 0 and 0.2 in the fifth, 1 in the last (closed at the
// top), 1.5, -1.01 and NaN nowhere.
TEST(ScoreHistogram, CountsPerBin) {
  testing::TempDir tmp;
  const std::filesystem::path path = tmp.path() / "h.csv";
  WriteHistogramCsv(
      path,
      {-1.0, -0.9, -0.75, 0.0, 0.2, 1.0, 1.5, -1.01, std::numeric_limits<double>::quiet_NaN()},
      0.25, 1.0);
  std::istringstream csv(ReadText(path));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "bin_low_m,bin_high_m,count");
  const std::vector<int> expected = {2, 1, 0, 0, 2, 0, 0, 1};
  for (int b = 0; b < 8; ++b) {
    ASSERT_TRUE(static_cast<bool>(std::getline(csv, line))) << b;
    double low = 0, high = 0;
    int count = -1;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%d", &low, &high, &count), 3) << line;
    EXPECT_DOUBLE_EQ(low, -1 + 0.25 * b);
    EXPECT_DOUBLE_EQ(high, -1 + 0.25 * (b + 1));
    EXPECT_EQ(count, expected[static_cast<std::size_t>(b)]) << line;
  }
  EXPECT_FALSE(static_cast<bool>(std::getline(csv, line)));
  EXPECT_NE(ErrorOf([&] { WriteHistogramCsv(path, {}, 0.3, 1.0); }).find("bin_m"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { WriteHistogramCsv(path, {}, 0.25, -1.0); }).find("range_m"),
            std::string::npos);
}

// --- Bad input ---------------------------------------------------------------------------------

// Each bad option is an InputError whose key names it (the contract of ScoreOptions::Check).
TEST(ScoreOptionsCheck, BadOptionsNameTheirKey) {
  const TriangleMesh truth = Rectangle(0, 1, 0, 1);
  const TriangleMesh recon = PointSet({{0.5, 0.5, 0}});
  struct Case {
    ScoreOptions options;
    const char* key;
  };
  std::vector<Case> cases;
  ScoreOptions o;
  o.tau_m = 0;
  cases.push_back({o, "score.tau_m"});
  o = ScoreOptions{};
  o.tau_m = 0.2;  // > max_distance_m 0.1
  cases.push_back({o, "score.tau_m"});
  o = ScoreOptions{};
  o.max_distance_m = std::numeric_limits<double>::quiet_NaN();
  cases.push_back({o, "score.max_distance_m"});
  o = ScoreOptions{};
  o.max_distance_m = -1;
  cases.push_back({o, "score.max_distance_m"});
  o = ScoreOptions{};
  o.truth_samples = 0;
  cases.push_back({o, "score.truth_samples"});
  o = ScoreOptions{};
  o.icp_iterations = 1001;
  cases.push_back({o, "score.icp_iterations"});
  o = ScoreOptions{};
  o.align = static_cast<ScoreOptions::Align>(7);
  cases.push_back({o, "score.align"});
  for (const Case& c : cases) {
    try {
      Score(recon, truth, c.options);
      ADD_FAILURE() << "no error for " << c.key;
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.key), std::string::npos) << e.what();
    }
  }
  try {
    AlignFromName("ICP");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "score.align");
    EXPECT_NE(std::string(e.what()).find("'ICP'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(AlignFromName("icp"), ScoreOptions::Align::kIcp);
  EXPECT_EQ(AlignFromName("none"), ScoreOptions::Align::kNone);
}

// A truth without a triangle of non-zero area, and a mesh with an index out of range.
TEST(ScoreOptionsCheck, BadMeshesAreInputErrors) {
  TriangleMesh degenerate;
  degenerate.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  degenerate.triangles = {{0, 1, 2}};
  EXPECT_NE(ErrorOf([&] {
              Score(PointSet({{0, 0, 0}}), degenerate, FewSamples());
            }).find("non-zero area"),
            std::string::npos);
  TriangleMesh broken = Rectangle(0, 1, 0, 1);
  broken.triangles.push_back({0, 1, 9});
  EXPECT_NE(ErrorOf([&] {
              Score(PointSet({{0, 0, 0}}), broken, FewSamples());
            }).find("vertex index 9"),
            std::string::npos);
}

// RunScore's own keys are checked before any file is read.
TEST(ScoreOptionsCheck, JobOptionsNameTheirKey) {
  ScoreJob job;
  job.reconstruction = "/nonexistent.ply";
  job.truth = "/nonexistent.ply";
  job.out = "/nonexistent/out";
  job.heatmap_saturation_m = 0;
  EXPECT_NE(ErrorOf([&] { RunScore(job); }).find("score.heatmap_saturation_m"), std::string::npos);
  job.heatmap_saturation_m = 0.02;
  job.histogram_bin_m = 0.0003;
  EXPECT_NE(ErrorOf([&] { RunScore(job); }).find("score.histogram_bin_m"), std::string::npos);
}

// --- The output directory ----------------------------------------------------------------------

// RunScore writes the four files (score.json equal to ScoreJson of the same inputs, histogram
// counts summing to the points within the range, config.json with the git revision), accepts a
// reconstruction directory (its mesh.ply), and refuses an existing output without force.
TEST(ScoreJobTest, WritesTheOutputDirectoryAtomically) {
  testing::TempDir tmp;
  const TriangleMesh truth = Icosphere(0.1, 2);
  TriangleMesh recon = Icosphere(0.103, 2);  // 3 mm outside
  WritePlyBinary(tmp.path() / "truth.ply", truth);
  std::filesystem::create_directories(tmp.path() / "recon");
  WritePlyBinary(tmp.path() / "recon" / "mesh.ply", recon);
  ScoreJob job;
  job.reconstruction = tmp.path() / "recon";
  job.truth = tmp.path() / "truth.ply";
  job.out = tmp.path() / "out";
  job.options.truth_samples = 5000;
  const ScoreSummary s = RunScore(job);
  EXPECT_EQ(s.reconstruction_ply, tmp.path() / "recon" / "mesh.ply");
  EXPECT_EQ(
      testing::ListEntries(job.out),
      (std::vector<std::string>{"config.json", "heatmap.ply", "histogram.csv", "score.json"}));
  EXPECT_EQ(ReadText(job.out / "score.json"), ScoreJson(Score(recon, truth, job.options)));
  // Vertices 3 mm outside the sphere, the truth's faces up to e inside it (the sphere test).
  EXPECT_GE(s.result.mean_m, 0.003 - 1e-12);
  EXPECT_LE(s.result.mean_m, 0.003 + score_test::TessellationError(truth, 0.1) + 1e-12);
  const nlohmann::json config = nlohmann::json::parse(ReadText(job.out / "config.json"));
  EXPECT_EQ(config.at("format"), "aquatof-score-config/1");
  EXPECT_FALSE(config.at("generator").at("git_revision").get<std::string>().empty());
  EXPECT_EQ(config.at("align"), "none");
  EXPECT_EQ(ReadColouredPly(job.out / "heatmap.ply").colours.size(), recon.vertices.size());
  std::istringstream csv(ReadText(job.out / "histogram.csv"));
  std::string line;
  std::getline(csv, line);
  long total = 0;
  while (std::getline(csv, line)) total += std::stol(line.substr(line.rfind(',') + 1));
  EXPECT_EQ(total, static_cast<long>(recon.vertices.size()));
  EXPECT_NE(ErrorOf([&] { RunScore(job); }).find("--force"), std::string::npos);
  job.force = true;
  EXPECT_NO_THROW(RunScore(job));
  EXPECT_EQ(testing::ListEntries(tmp.path()),
            (std::vector<std::string>{"out", "recon", "truth.ply"}));
  job.reconstruction = tmp.path() / "truth.ply.missing";
  EXPECT_NE(ErrorOf([&] { RunScore(job); }).find("not found"), std::string::npos);
}

// --- Determinism -------------------------------------------------------------------------------

// The same inputs give the same bytes on 1 and 2 threads (fixed-block reductions), ICP included.
// Oracle: the other run.
TEST(ScoreDeterminism, OneAndTwoThreadsGiveIdenticalResults) {
  const double radius = 0.1;
  const TriangleMesh truth = Icosphere(radius, 3);
  const RandomStream random(21);
  std::vector<Eigen::Vector3d> points;
  for (std::uint64_t i = 0; i < 12000; ++i) {
    const Eigen::Vector3d u = UnitFromUniforms(random.Uniform(3 * i), random.Uniform(3 * i + 1));
    points.push_back((radius + 0.002 * random.Normal(3 * i + 2) + 0.001) * u +
                     Eigen::Vector3d(0.003, 0, -0.002));
  }
  ScoreOptions options;
  options.align = ScoreOptions::Align::kIcp;
  options.truth_samples = 20000;
  const auto run = [&](int threads) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                    static_cast<std::size_t>(threads));
    return Score(PointSet(points), truth, options);
  };
  const ScoreResult one = run(1);
  const ScoreResult two = run(2);
  EXPECT_EQ(ScoreJson(one), ScoreJson(two));
  EXPECT_EQ(one.signed_distances, two.signed_distances);
  EXPECT_GT(one.icp_iterations, 1);
}

}  // namespace
}  // namespace aquatof
