#include "aquatof/sim/builtin_assets.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "aquatof/core/error.h"

namespace aquatof {
namespace {

using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

// Each asset is built once per test binary run (the basketball is the slow one, ~20k triangles).
const TriangleMesh& Asset(const std::string& name) {
  static std::map<std::string, TriangleMesh> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, MakeBuiltinAsset(name)).first;
  return it->second;
}

bool IsClosed(const std::string& name) {
  return name != "pool_wall" && name != "checkerboard";
}

struct Box {
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d hi = Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void Extend(const Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Vector3d Size() const { return hi - lo; }
  Vector3d Centre() const { return 0.5 * (lo + hi); }
};

Box VertexBox(const TriangleMesh& mesh) {
  Box box;
  for (const Vector3d& p : mesh.vertices) box.Extend(p);
  return box;
}

// Box of the vertices of the triangles with the given albedo.
Box AlbedoBox(const TriangleMesh& mesh, float albedo) {
  Box box;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.nir_albedo[t] != albedo) continue;
    for (int k = 0; k < 3; ++k) box.Extend(mesh.vertices[mesh.triangles[t][k]]);
  }
  return box;
}

Vector3d Corner(const TriangleMesh& mesh, std::size_t t, int k) {
  return mesh.vertices[mesh.triangles[t][k]];
}

Vector3d AreaVector(const TriangleMesh& mesh, std::size_t t) {
  return 0.5 *
         (Corner(mesh, t, 1) - Corner(mesh, t, 0)).cross(Corner(mesh, t, 2) - Corner(mesh, t, 0));
}

double Area(const TriangleMesh& mesh) {
  double area = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) area += AreaVector(mesh, t).norm();
  return area;
}

// Connected components (triangles sharing a vertex); returns a label per triangle.
std::vector<int> ComponentLabels(const TriangleMesh& mesh, int* count) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Eigen::Vector3i& f : mesh.triangles) {
    parent[find(f[1])] = find(f[0]);
    parent[find(f[2])] = find(f[0]);
  }
  std::map<int, int> label_of_root;
  std::vector<int> labels;
  for (const Eigen::Vector3i& f : mesh.triangles) {
    labels.push_back(
        label_of_root.emplace(find(f[0]), static_cast<int>(label_of_root.size())).first->second);
  }
  *count = static_cast<int>(label_of_root.size());
  return labels;
}

// Signed volume of each component (divergence theorem): positive for outward normals.
std::vector<double> ComponentVolumes(const TriangleMesh& mesh) {
  int count = 0;
  const std::vector<int> labels = ComponentLabels(mesh, &count);
  std::vector<double> volumes(count, 0.0);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    volumes[labels[t]] +=
        Corner(mesh, t, 0).dot(Corner(mesh, t, 1).cross(Corner(mesh, t, 2))) / 6.0;
  }
  return volumes;
}

// Empty if every directed edge occurs exactly once and its reverse exactly once (a closed,
// edge-manifold, consistently oriented surface); otherwise a description of the first fault.
std::string WatertightFault(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const Eigen::Vector3i& f : mesh.triangles) {
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) return "degenerate triangle";
    for (int e = 0; e < 3; ++e) ++directed[{f[e], f[(e + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) {
      return "edge " + std::to_string(edge.first) + "-" + std::to_string(edge.second) + " used " +
             std::to_string(count) + " times, reverse " +
             std::to_string(reverse == directed.end() ? 0 : reverse->second) + " times";
    }
  }
  return "";
}

// Albedo of the triangle of a planar (z = 0) mesh containing (x, y), if any.
std::optional<float> AlbedoAt(const TriangleMesh& mesh, double x, double y) {
  const Eigen::Vector2d p(x, y);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector2d a = Corner(mesh, t, 0).head<2>(), b = Corner(mesh, t, 1).head<2>(),
                          c = Corner(mesh, t, 2).head<2>();
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
      return u.x() * v.y() - u.y() * v.x();
    };
    const double d0 = cross(b - a, p - a), d1 = cross(c - b, p - b), d2 = cross(a - c, p - c);
    const bool all_non_negative = d0 >= 0 && d1 >= 0 && d2 >= 0;
    const bool all_non_positive = d0 <= 0 && d1 <= 0 && d2 <= 0;
    if (all_non_negative || all_non_positive) return mesh.nir_albedo[t];
  }
  return std::nullopt;
}

// Oracle: the TriangleMesh invariants stated in core/mesh.h, and the size budget in the brief.
TEST(BuiltinAssets, EveryNameBuildsWithConsistentSizes) {
  const std::vector<std::string> names = BuiltinAssetNames();
  ASSERT_EQ(names.size(), 10u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const TriangleMesh& mesh = Asset(name);
    ASSERT_GT(mesh.triangles.size(), 0u);
    EXPECT_LT(mesh.triangles.size(), 50000u);
    ASSERT_EQ(mesh.nir_albedo.size(), mesh.triangles.size());
    for (const Vector3d& p : mesh.vertices) ASSERT_TRUE(p.allFinite());
    for (const Eigen::Vector3i& f : mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(f[k], 0);
        ASSERT_LT(f[k], static_cast<int>(mesh.vertices.size()));
      }
    }
    for (const float albedo : mesh.nir_albedo) {
      ASSERT_GE(albedo, 0.0f);
      ASSERT_LE(albedo, 1.0f);
    }
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      ASSERT_GT(AreaVector(mesh, t).norm(), 1e-12) << "triangle " << t;
    }
    // The library's own checks agree.
    EXPECT_NO_THROW(mesh.Check(name));
    const Box box = VertexBox(mesh);
    EXPECT_TRUE(mesh.Bounds().min() == box.lo && mesh.Bounds().max() == box.hi);
    EXPECT_NEAR(mesh.SurfaceArea(), Area(mesh), 1e-12);
  }
}

// Oracle: the dimensions documented in scenes/README.md, and the origin at the box centre. Boxes
// with curved or tilted parts are derived from the documented part geometry.
TEST(BuiltinAssets, BoundingBoxesMatchDocumentedDimensions) {
  // Coffee mug: from the wall (-outer radius) to the handle (outer + major + tube radius).
  const double mug_x = 0.041 + 0.030 + 0.007 + 0.041;
  // Trophy stand: the tilted plate's highest point must stay below the side walls' top.
  const double tilt = 20.0 * kPi / 180.0;
  const double plate_rise = 0.09 * std::cos(tilt) + 0.006 * std::sin(tilt);
  ASSERT_LT(plate_rise, 0.15);
  const std::map<std::string, Vector3d> expected = {
      {"pool_wall", {3.0, 2.0, 0.0}},
      {"basketball", Vector3d::Constant(2 * 0.119)},
      // Side windows and the front windows/door stand 3 mm proud; roof 0.06 on a 0.10 body.
      {"house", {0.16 + 2 * 0.003, 0.10 + 0.06, 0.12 + 0.003}},
      {"rubiks_cube", Vector3d::Constant(0.060 + 2 * 0.001)},
      {"trophy_stand", {0.20, 0.02 + 0.15, 0.12}},
      {"cement_brick", {0.20, 0.06, 0.10}},
      {"coffee_mug", {mug_x, 0.095, 2 * 0.041}},
      {"black_rubber_shoe", {0.29, 0.12, 0.10}},
      {"checkerboard", {0.27, 0.30, 0.0}},
  };
  for (const std::string& name : BuiltinAssetNames()) {
    SCOPED_TRACE(name);
    const Box box = VertexBox(Asset(name));
    EXPECT_LT(box.Centre().norm(), 1e-9);
    const auto it = expected.find(name);
    if (it == expected.end()) {
      EXPECT_EQ(name, "table_plant");  // random leaves; see TablePlantPotAndLeaves
      continue;
    }
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(box.Size()[axis], it->second[axis], 1e-6);
  }
}

// Oracle: a closed, consistently oriented surface has every directed edge matched by its reverse
// exactly once; outward normals give a positive enclosed volume for every component.
TEST(BuiltinAssets, ClosedSolidsAreWatertightWithOutwardNormals) {
  for (const std::string& name : BuiltinAssetNames()) {
    if (!IsClosed(name)) continue;
    SCOPED_TRACE(name);
    const TriangleMesh& mesh = Asset(name);
    EXPECT_EQ(WatertightFault(mesh), "");
    for (const double volume : ComponentVolumes(mesh)) EXPECT_GT(volume, 0.0);
  }
}

// Oracle: the documented plane z = 0 with the printed side facing -z.
TEST(BuiltinAssets, SingleSidedAssetsArePlanarAndFaceMinusZ) {
  for (const std::string name : {"pool_wall", "checkerboard"}) {
    SCOPED_TRACE(name);
    const TriangleMesh& mesh = Asset(name);
    for (const Vector3d& p : mesh.vertices) ASSERT_EQ(p.z(), 0.0);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      ASSERT_LT(AreaVector(mesh, t).z(), 0.0) << "triangle " << t;
    }
    // Covers the documented rectangle without gaps or overlaps: projected area = size product.
    const Box box = VertexBox(mesh);
    EXPECT_NEAR(Area(mesh), box.Size().x() * box.Size().y(), 1e-9);
  }
}

// Oracle: closed-form sphere geometry (r = 0.119 m); the seam area is three bands of width 2h on
// the sphere (Archimedes: area 2 pi r 2h each) minus their six pairwise overlaps (~(2h)^2 each).
TEST(BuiltinAssets, BasketballApproximatesTheSphere) {
  const TriangleMesh& mesh = Asset("basketball");
  const double r = 0.119, h = 0.003;
  for (const Vector3d& p : mesh.vertices) ASSERT_NEAR(p.norm(), r, 2e-4);
  // The flat triangles' largest deviation is inside them; centroids and edge midpoints bound it.
  double worst = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vector3d a = Corner(mesh, t, 0), b = Corner(mesh, t, 1), c = Corner(mesh, t, 2);
    for (const Vector3d& q : {Vector3d((a + b + c) / 3.0), Vector3d((a + b) / 2.0),
                              Vector3d((b + c) / 2.0), Vector3d((c + a) / 2.0)}) {
      worst = std::max(worst, std::abs(q.norm() - r));
    }
  }
  EXPECT_LT(worst, 2e-4);
  const double sphere_area = 4.0 * kPi * r * r;
  EXPECT_NEAR(Area(mesh) / sphere_area, 1.0, 5e-3);
  const std::vector<double> volumes = ComponentVolumes(mesh);
  ASSERT_EQ(volumes.size(), 1u);
  EXPECT_NEAR(volumes[0] / (4.0 / 3.0 * kPi * r * r * r), 1.0, 7.5e-3);

  double seam_area = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.nir_albedo[t] == 0.03f) {
      seam_area += AreaVector(mesh, t).norm();
    } else {
      ASSERT_EQ(mesh.nir_albedo[t], 0.35f);
    }
  }
  const double expected_seam = 3.0 * 2.0 * kPi * r * 2.0 * h - 6.0 * (2.0 * h) * (2.0 * h);
  EXPECT_NEAR(seam_area / expected_seam, 1.0, 0.01);
}

// Oracle: the documented layout (square (0, 0) black, alternating) and the corner formula
// x = -0.105 + 0.030 (i + 1), y = -0.120 + 0.030 (j + 1).
TEST(BuiltinAssets, CheckerboardAlbedoAndInnerCorners) {
  const TriangleMesh& mesh = Asset("checkerboard");
  const double s = kCheckerboardSquare_m;
  auto square_centre_albedo = [&](int i, int j) {
    return AlbedoAt(mesh, -0.105 + s * (i + 0.5), -0.120 + s * (j + 0.5));
  };
  EXPECT_EQ(square_centre_albedo(0, 0), 0.05f);
  EXPECT_EQ(square_centre_albedo(1, 0), 0.9f);
  EXPECT_EQ(square_centre_albedo(0, 1), 0.9f);
  EXPECT_EQ(square_centre_albedo(6, 7), 0.9f);  // 6 + 7 odd: white
  EXPECT_EQ(square_centre_albedo(6, 6), 0.05f);
  EXPECT_EQ(AlbedoAt(mesh, -0.12, -0.135), 0.9f);  // margin
  EXPECT_EQ(AlbedoAt(mesh, 0.12, 0.135), 0.9f);

  const std::vector<Vector3d> corners = CheckerboardInnerCorners();
  ASSERT_EQ(corners.size(), 42u);
  const std::set<std::array<double, 3>> vertices = [&] {
    std::set<std::array<double, 3>> v;
    for (const Vector3d& p : mesh.vertices) v.insert({p.x(), p.y(), p.z()});
    return v;
  }();
  const double d = 0.25 * s;
  for (int j = 0; j < 7; ++j) {
    for (int i = 0; i < 6; ++i) {
      SCOPED_TRACE("corner " + std::to_string(i) + "," + std::to_string(j));
      const Vector3d& c = corners[j * 6 + i];
      EXPECT_NEAR(c.x(), -0.105 + 0.030 * (i + 1), 1e-12);
      EXPECT_NEAR(c.y(), -0.120 + 0.030 * (j + 1), 1e-12);
      EXPECT_EQ(c.z(), 0.0);
      EXPECT_TRUE(vertices.count({c.x(), c.y(), c.z()})) << "not a mesh vertex";
      // On a square boundary: the four squares meeting there alternate black and white.
      const auto pp = AlbedoAt(mesh, c.x() + d, c.y() + d),
                 mm = AlbedoAt(mesh, c.x() - d, c.y() - d);
      const auto pm = AlbedoAt(mesh, c.x() + d, c.y() - d),
                 mp = AlbedoAt(mesh, c.x() - d, c.y() + d);
      ASSERT_TRUE(pp && mm && pm && mp);
      EXPECT_EQ(*pp, *mm);
      EXPECT_EQ(*pm, *mp);
      EXPECT_NE(*pp, *pm);
      // Square (i, j) is the one at -x, -y of corner (i, j): black when i + j is even.
      EXPECT_EQ(*mm, (i + j) % 2 == 0 ? 0.05f : 0.9f);
    }
  }
}

// Oracle: tile fraction per pitch cell is ((0.125 - 0.004) / 0.125)^2, so the area-weighted mean
// albedo is 0.55 f + 0.35 (1 - f).
TEST(BuiltinAssets, PoolWallTileAndGroutPattern) {
  const TriangleMesh& mesh = Asset("pool_wall");
  double weighted = 0.0, area = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const double a = AreaVector(mesh, t).norm();
    weighted += a * static_cast<double>(mesh.nir_albedo[t]);
    area += a;
  }
  const double mean = weighted / area;
  const double f = std::pow((0.125 - 0.004) / 0.125, 2);
  EXPECT_GT(mean, 0.35);
  EXPECT_LT(mean, 0.55);
  EXPECT_NEAR(mean, 0.55 * f + 0.35 * (1.0 - f), 1e-6);
  EXPECT_EQ(AlbedoAt(mesh, -1.5 + 0.0625, -1.0 + 0.0625), 0.55f);  // a tile centre
  EXPECT_EQ(AlbedoAt(mesh, -1.5 + 0.125, -1.0 + 0.0625), 0.35f);   // a grout line
}

// Oracle: closed-form volumes of the documented shapes.
TEST(BuiltinAssets, ClosedFormVolumes) {
  // Brick minus its frog: one component, no embedded parts, so exact.
  const std::vector<double> brick = ComponentVolumes(Asset("cement_brick"));
  ASSERT_EQ(brick.size(), 1u);
  EXPECT_NEAR(brick[0], 0.20 * 0.06 * 0.10 - 0.12 * 0.01 * 0.05, 1e-15);
  // House: body box plus roof prism (the largest component); 4 windows and a door besides.
  std::vector<double> house = ComponentVolumes(Asset("house"));
  ASSERT_EQ(house.size(), 6u);
  std::sort(house.begin(), house.end());
  EXPECT_NEAR(house.back(), 0.16 * (0.12 * 0.10 + 0.5 * 0.12 * 0.06), 1e-15);
  // Mug body: an open shell with a floor, as a cylinder; the tessellated circle (>= 96 sides)
  // loses less than 0.1 % of the area.
  std::vector<double> mug = ComponentVolumes(Asset("coffee_mug"));
  ASSERT_EQ(mug.size(), 2u);
  std::sort(mug.begin(), mug.end());
  const double shell = kPi * (0.041 * 0.041 * 0.095 - 0.037 * 0.037 * (0.095 - 0.006));
  EXPECT_NEAR(mug.back() / shell, 1.0, 1e-3);
  // Shoe: sole, upper and collar.
  EXPECT_EQ(ComponentVolumes(Asset("black_rubber_shoe")).size(), 3u);
  // Rubik's cube: body plus 6 x 9 stickers; trophy: base, two walls, plate.
  EXPECT_EQ(ComponentVolumes(Asset("rubiks_cube")).size(), 55u);
  EXPECT_EQ(ComponentVolumes(Asset("trophy_stand")).size(), 4u);
}

// Oracle: the documented 20 degree backward tilt: the plate's front face (0.12 x 0.09 m) has the
// normal (0, -sin 20, -cos 20) (it looks toward the camera and slightly up), its back the reverse.
TEST(BuiltinAssets, TrophyPlateIsTiltedBackTwentyDegrees) {
  const TriangleMesh& mesh = Asset("trophy_stand");
  const double tilt = 20.0 * kPi / 180.0;
  const Vector3d front_normal(0.0, -std::sin(tilt), -std::cos(tilt));
  double front_area = 0.0, back_area = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vector3d n = AreaVector(mesh, t);
    if (n.normalized().dot(front_normal) > 1.0 - 1e-12) front_area += n.norm();
    if (n.normalized().dot(-front_normal) > 1.0 - 1e-12) back_area += n.norm();
  }
  EXPECT_NEAR(front_area, 0.12 * 0.09, 1e-12);
  EXPECT_NEAR(back_area, 0.12 * 0.09, 1e-12);
}

// Oracle: the documented pot (radii 0.06 / 0.045, height 0.09) and leaf placement (40 closed
// leaves, 0.05-0.08 m long, within 0.15 m above the rim, based at or above the rim and reaching
// below their base by at most half the width times sin(30 deg) of roll plus half the thickness).
TEST(BuiltinAssets, TablePlantPotAndLeaves) {
  const TriangleMesh& mesh = Asset("table_plant");
  const Box pot = AlbedoBox(mesh, 0.4f);
  EXPECT_NEAR(pot.Size().x(), 0.12, 1e-6);
  EXPECT_NEAR(pot.Size().y(), 0.09, 1e-6);
  EXPECT_NEAR(pot.Size().z(), 0.12, 1e-6);
  const Box all = VertexBox(mesh);
  EXPECT_NEAR(pot.hi.y(), all.hi.y(), 1e-12);  // the pot's bottom is the lowest point
  const double rim_y = pot.lo.y();
  const Vector3d axis = pot.Centre();

  int count = 0;
  const std::vector<int> labels = ComponentLabels(mesh, &count);
  EXPECT_EQ(count, 41);
  std::map<int, Box> leaves;
  // Horizontal reach from the axis: base radius + length + half width + half thickness.
  const double reach = 0.02 + 0.08 + 0.01 + 0.00025;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (mesh.nir_albedo[t] == 0.4f) continue;
    ASSERT_EQ(mesh.nir_albedo[t], 0.45f);
    for (int k = 0; k < 3; ++k) {
      const Vector3d p = Corner(mesh, t, k);
      leaves[labels[t]].Extend(p);
      EXPECT_LE(std::hypot(p.x() - axis.x(), p.z() - axis.z()), reach);
    }
  }
  ASSERT_EQ(leaves.size(), 40u);
  for (const auto& [label, box] : leaves) {
    SCOPED_TRACE("leaf " + std::to_string(label));
    EXPECT_GE(box.lo.y(), rim_y - 0.15);
    EXPECT_LE(box.hi.y(), rim_y + 0.5 * 0.02 * std::sin(30.0 * kPi / 180.0) + 0.5 * 0.0005 + 1e-12);
    // Box diagonal: at least the length, at most length plus width and thickness.
    EXPECT_GE(box.Size().norm(), 0.05);
    EXPECT_LE(box.Size().norm(), 0.08 + 0.02 + 0.001);
  }
}

// Oracle: the API contract (InputError naming every valid name).
TEST(BuiltinAssets, UnknownNameThrowsInputErrorListingValidNames) {
  try {
    MakeBuiltinAsset("nope");
    FAIL() << "no exception";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("nope"), std::string::npos) << message;
    for (const std::string& name : BuiltinAssetNames()) {
      EXPECT_NE(message.find(name), std::string::npos) << message;
    }
  }
}

// Oracle: determinism contract: a fresh build is bit-identical to the cached one.
TEST(BuiltinAssets, RepeatedBuildsAreIdentical) {
  for (const std::string& name : BuiltinAssetNames()) {
    SCOPED_TRACE(name);
    const TriangleMesh fresh = MakeBuiltinAsset(name);
    const TriangleMesh& first = Asset(name);
    EXPECT_TRUE(fresh.vertices == first.vertices);
    EXPECT_TRUE(fresh.triangles == first.triangles);
    EXPECT_TRUE(fresh.nir_albedo == first.nir_albedo);
  }
}

}  // namespace
}  // namespace aquatof
