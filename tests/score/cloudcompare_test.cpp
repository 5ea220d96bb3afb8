// The scorer against an independent implementation: CloudCompare's cloud-to-mesh distance
// (Debian's cloudcompare, run headless). Issue 4: same inputs, mean_abs within 1 %. Skipped, with
// a message, where CloudCompare is not installed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "aquatof/core/rng.h"
#include "aquatof/score/score.h"
#include "common/test_util.h"
#include "score_test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

bool HaveCloudCompare() {
  return std::system("command -v CloudCompare >/dev/null 2>&1") == 0;
}

void WriteAsciiPly(const fs::path& path, const TriangleMesh& mesh) {
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << mesh.vertices.size()
      << "\nproperty double x\nproperty double y\nproperty double z\n";
  if (!mesh.triangles.empty()) {
    out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\n";
  }
  out << "end_header\n";
  char line[128];
  for (const Eigen::Vector3d& v : mesh.vertices) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", v.x(), v.y(), v.z());
    out << line;
  }
  for (const Eigen::Vector3i& t : mesh.triangles)
    out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  ASSERT_TRUE(out.good()) << path;
}

// The radius factor of the bumpy sphere at unit direction u: 1 + 0.15 sin(3 theta) cos(2 phi).
double Bump(const Eigen::Vector3d& u) {
  const double theta = std::acos(std::clamp(u.z(), -1.0, 1.0));
  const double phi = std::atan2(u.y(), u.x());
  return 1.0 + 0.15 * std::sin(3 * theta) * std::cos(2 * phi);
}

// A non-convex truth (an icosphere of radius 0.1 m, level 4, 5120 faces, its vertices displaced
// radially by Bump) and 20000 points of the smooth bumpy surface, in random directions, with
// Gaussian radial noise of 3 mm: the distances mix noise, tessellation and curvature, and some
// closest points fall on edges and vertices. Both tools get the same two PLY files; the figure
// compared is the mean of |distance| over all points (max_distance_m 1 m: no outlier).
TEST(CloudCompare, MeanAbsoluteCloudToMeshDistanceAgreesWithinOnePercent) {
  if (!HaveCloudCompare()) {
    GTEST_SKIP() << "CloudCompare is not installed (apt-get install cloudcompare): the "
                    "cross-check against its cloud-to-mesh distance did not run";
  }
  testing::TempDir tmp;
  TriangleMesh mesh = score_test::Icosphere(0.1, 4);
  for (Eigen::Vector3d& v : mesh.vertices) v *= Bump(v.normalized());
  const RandomStream random(31);
  std::vector<Eigen::Vector3d> points;
  for (std::uint64_t i = 0; i < 20000; ++i) {
    const Eigen::Vector3d u =
        score_test::UnitFromUniforms(random.Uniform(3 * i), random.Uniform(3 * i + 1));
    points.push_back((0.1 * Bump(u) + 0.003 * random.Normal(3 * i + 2)) * u);
  }
  const TriangleMesh cloud = score_test::PointSet(points);
  WriteAsciiPly(tmp.path() / "mesh.ply", mesh);
  WriteAsciiPly(tmp.path() / "cloud.ply", cloud);

  const std::string command = "cd '" + tmp.path().string() +
                              "' && QT_QPA_PLATFORM=offscreen CloudCompare -SILENT -NO_TIMESTAMP "
                              "-AUTO_SAVE OFF -C_EXPORT_FMT ASC -PREC 12 -SEP SPACE "
                              "-O cloud.ply -O mesh.ply -c2m_dist -SAVE_CLOUDS FILE c2m.asc "
                              ">cloudcompare.log 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command;
  std::ifstream asc(tmp.path() / "c2m.asc");
  ASSERT_TRUE(asc.good()) << "CloudCompare wrote no c2m.asc; see " << command;
  // Lines "x y z distance" in the input order.
  std::vector<double> theirs;
  for (std::string line; std::getline(asc, line);) {
    std::istringstream s(line);
    double x = 0, y = 0, z = 0, d = 0;
    if (s >> x >> y >> z >> d) theirs.push_back(d);
  }
  ASSERT_EQ(theirs.size(), points.size());

  ScoreOptions options;
  options.max_distance_m = 1.0;
  options.truth_samples = 1000;
  const ScoreResult ours = Score(cloud, mesh, options);
  double mean_abs_theirs = 0, mean_theirs = 0, max_abs_difference = 0;
  for (std::size_t i = 0; i < theirs.size(); ++i) {
    mean_abs_theirs += std::abs(theirs[i]);
    mean_theirs += theirs[i];
    max_abs_difference = std::max(
        max_abs_difference, std::abs(std::abs(theirs[i]) - std::abs(ours.signed_distances[i])));
  }
  mean_abs_theirs /= static_cast<double>(theirs.size());
  mean_theirs /= static_cast<double>(theirs.size());
  const double relative = std::abs(ours.mean_abs_m - mean_abs_theirs) / mean_abs_theirs;
  std::printf(
      "CloudCompare cross-check, %zu points: mean_abs ours %.9g m, CloudCompare %.9g m "
      "(relative difference %.3g); signed mean ours %.9g m, CloudCompare %.9g m; largest "
      "per-point | |d| difference | %.3g m\n",
      theirs.size(), ours.mean_abs_m, mean_abs_theirs, relative, ours.mean_m, mean_theirs,
      max_abs_difference);
  RecordProperty("mean_abs_relative_difference", std::to_string(relative));
  EXPECT_LT(relative, 0.01);
}

}  // namespace
}  // namespace aquatof
