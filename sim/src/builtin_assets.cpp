#include "aquatof/sim/builtin_assets.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <utility>

#include "aquatof/core/error.h"
#include "aquatof/core/rng.h"

namespace aquatof {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

// Parts attached to a body (windows, stickers, walls on a base) reach this far into it, so that
// no two faces are coplanar and coincident where parts meet. Always hidden inside the body.
constexpr double kEmbed_m = 0.001;

// ---------------------------------------------------------------------------------------------
// Small mesh-building helpers. They work on TriangleMesh's vectors directly (no TriangleMesh
// methods), and every one keeps a closed part watertight: vertices are shared within a part and
// never between parts.

int AddVertex(TriangleMesh& mesh, const Vector3d& p) {
  mesh.vertices.push_back(p);
  return static_cast<int>(mesh.vertices.size()) - 1;
}

void AddTriangle(TriangleMesh& mesh, int a, int b, int c, float albedo) {
  mesh.triangles.emplace_back(a, b, c);
  mesh.nir_albedo.push_back(albedo);
}

// Fan-triangulates the planar convex polygon `ring` (cyclic order, either sense), wound so that
// its normal points along `outward`.
void AddPolygonFacing(TriangleMesh& mesh, std::vector<int> ring, const Vector3d& outward,
                      float albedo) {
  const Vector3d p0 = mesh.vertices[ring[0]];
  Vector3d normal = Vector3d::Zero();
  for (std::size_t k = 1; k + 1 < ring.size(); ++k) {
    normal += (mesh.vertices[ring[k]] - p0).cross(mesh.vertices[ring[k + 1]] - p0);
  }
  if (normal.dot(outward) < 0.0) std::reverse(ring.begin() + 1, ring.end());
  for (std::size_t k = 1; k + 1 < ring.size(); ++k) {
    AddTriangle(mesh, ring[0], ring[k], ring[k + 1], albedo);
  }
}

// A closed convex hexahedron from its 8 corners, corner index bits (x, y, z) = (1, 2, 4) telling
// which end of each local axis the corner is at. Faces point away from the centroid.
void AddBoxFromCorners(TriangleMesh& mesh, const std::array<Vector3d, 8>& corners, float albedo) {
  std::array<int, 8> v{};
  Vector3d centroid = Vector3d::Zero();
  for (int c = 0; c < 8; ++c) {
    v[c] = AddVertex(mesh, corners[c]);
    centroid += corners[c] / 8.0;
  }
  for (int axis = 0; axis < 3; ++axis) {
    const int bit = 1 << axis, b1 = 1 << ((axis + 1) % 3), b2 = 1 << ((axis + 2) % 3);
    for (const int side : {0, bit}) {
      const std::vector<int> ring = {v[side], v[side | b1], v[side | b1 | b2], v[side | b2]};
      Vector3d face_centre = Vector3d::Zero();
      for (const int index : ring) face_centre += mesh.vertices[index] / 4.0;
      AddPolygonFacing(mesh, ring, face_centre - centroid, albedo);
    }
  }
}

void AddAlignedBox(TriangleMesh& mesh, const Vector3d& lo, const Vector3d& hi, float albedo) {
  std::array<Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c) {
    corners[c] =
        Vector3d((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
  }
  AddBoxFromCorners(mesh, corners, albedo);
}

// A box with local axes = columns of `axes` (orthonormal), centred at `centre`.
void AddOrientedBox(TriangleMesh& mesh, const Vector3d& centre, const Eigen::Matrix3d& axes,
                    const Vector3d& half_extent, float albedo) {
  std::array<Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c) {
    const Vector3d local((c & 1) ? half_extent.x() : -half_extent.x(),
                         (c & 2) ? half_extent.y() : -half_extent.y(),
                         (c & 4) ? half_extent.z() : -half_extent.z());
    corners[c] = centre + axes * local;
  }
  AddBoxFromCorners(mesh, corners, albedo);
}

// Connects closed loops of equal size into a tube, optionally closed at each end by a fan to a
// pole. Winding rule: with t the direction of increasing index along a loop and d the direction
// from one loop to the next, the normal is t x d; callers order their loops so that is outward.
void AddRingStack(TriangleMesh& mesh, const std::vector<std::vector<Vector3d>>& rings,
                  const std::optional<Vector3d>& start_pole,
                  const std::optional<Vector3d>& end_pole, float albedo) {
  std::vector<std::vector<int>> ids;
  for (const auto& ring : rings) {
    std::vector<int> ring_ids;
    for (const Vector3d& p : ring) ring_ids.push_back(AddVertex(mesh, p));
    ids.push_back(std::move(ring_ids));
  }
  const std::size_t n = rings.front().size();
  for (std::size_t k = 0; k + 1 < ids.size(); ++k) {
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t b = (a + 1) % n;
      AddTriangle(mesh, ids[k][a], ids[k][b], ids[k + 1][b], albedo);
      AddTriangle(mesh, ids[k][a], ids[k + 1][b], ids[k + 1][a], albedo);
    }
  }
  if (start_pole) {
    const int pole = AddVertex(mesh, *start_pole);
    for (std::size_t a = 0; a < n; ++a) {
      AddTriangle(mesh, pole, ids.front()[(a + 1) % n], ids.front()[a], albedo);
    }
  }
  if (end_pole) {
    const int pole = AddVertex(mesh, *end_pole);
    for (std::size_t a = 0; a < n; ++a) {
      AddTriangle(mesh, ids.back()[a], ids.back()[(a + 1) % n], pole, albedo);
    }
  }
}

// A closed surface of revolution about the vertical axis through `base` ("up" is -y). Profile
// points are (r, h): radius and height above `base`; r is scaled by scale_x along x and scale_z
// along z (scales other than 1 give an elliptical lathe). The profile starts and ends on the axis
// (r = 0) and runs counter-clockwise in the (r right, h up) half-plane, i.e. with the solid on its
// left, which makes the normals outward. `segments` is a multiple of 4 so that the extreme points
// along x and z are vertices.
void AddLathe(TriangleMesh& mesh, const Vector3d& base, const std::vector<Vector2d>& profile,
              int segments, double scale_x, double scale_z, float albedo) {
  std::vector<std::vector<Vector3d>> rings;
  for (std::size_t k = 1; k + 1 < profile.size(); ++k) {
    std::vector<Vector3d> ring;
    for (int a = 0; a < segments; ++a) {
      const double phi = 2.0 * kPi * a / segments;
      ring.push_back(base + Vector3d(scale_x * profile[k].x() * std::cos(phi), -profile[k].y(),
                                     scale_z * profile[k].x() * std::sin(phi)));
    }
    rings.push_back(std::move(ring));
  }
  AddRingStack(mesh, rings, base + Vector3d(0.0, -profile.front().y(), 0.0),
               base + Vector3d(0.0, -profile.back().y(), 0.0), albedo);
}

// A closed vertical cylinder standing on `base` (its bottom centre), height upward (-y).
void AddCylinder(TriangleMesh& mesh, const Vector3d& base, double radius, double height,
                 int segments, float albedo) {
  AddLathe(mesh, base, {{0.0, 0.0}, {radius, 0.0}, {radius, height}, {0.0, height}}, segments, 1.0,
           1.0, albedo);
}

// A rectilinear grid of quads in the plane z = 0, facing -z, with one albedo per cell.
TriangleMesh MakePlanarGrid(const std::vector<double>& xs, const std::vector<double>& ys,
                            const std::function<float(int, int)>& cell_albedo) {
  TriangleMesh mesh;
  const int nx = static_cast<int>(xs.size());
  for (const double y : ys) {
    for (const double x : xs) AddVertex(mesh, Vector3d(x, y, 0.0));
  }
  for (int iy = 0; iy + 1 < static_cast<int>(ys.size()); ++iy) {
    for (int ix = 0; ix + 1 < nx; ++ix) {
      const int v00 = iy * nx + ix, v10 = v00 + 1, v01 = v00 + nx, v11 = v01 + 1;
      const float albedo = cell_albedo(ix, iy);
      // (v01 - v00) x (v11 - v00) = +y x (+x +y) = -z.
      AddTriangle(mesh, v00, v01, v11, albedo);
      AddTriangle(mesh, v00, v11, v10, albedo);
    }
  }
  return mesh;
}

// Axis-aligned bounds computed here (TriangleMesh::Bounds lives in core and is not relied on).
std::pair<Vector3d, Vector3d> VertexBounds(const TriangleMesh& mesh) {
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d hi = -lo;
  for (const Vector3d& p : mesh.vertices) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo, hi};
}

void CentreOnBounds(TriangleMesh& mesh) {
  const auto [lo, hi] = VertexBounds(mesh);
  const Vector3d centre = 0.5 * (lo + hi);
  for (Vector3d& p : mesh.vertices) p -= centre;
}

// ---------------------------------------------------------------------------------------------
// Sphere helpers for the basketball.

// Icosahedron subdivided `levels` times (20 * 4^levels triangles), vertices on the sphere. The
// icosahedron is oriented so that the six points (+-r, 0, 0), (0, +-r, 0), (0, 0, +-r) are edge
// midpoints of the first subdivision, hence vertices: the bounding box is exact.
TriangleMesh MakeIcosphere(double radius, int levels) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> unit = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                                {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                                {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  for (Vector3d& p : unit) p.normalize();
  std::vector<Eigen::Vector3i> faces = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  // Outward winding for a convex solid around the origin: the normal agrees with the centroid.
  for (Eigen::Vector3i& f : faces) {
    const Vector3d& a = unit[f[0]];
    const Vector3d& b = unit[f[1]];
    const Vector3d& c = unit[f[2]];
    if ((b - a).cross(c - a).dot(a + b + c) < 0.0) std::swap(f[1], f[2]);
  }
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const std::pair<int, int> key = std::minmax(a, b);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      unit.push_back((unit[a] + unit[b]).normalized());
      const int index = static_cast<int>(unit.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<Eigen::Vector3i> finer;
    finer.reserve(faces.size() * 4);
    for (const Eigen::Vector3i& f : faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      finer.emplace_back(f[0], ab, ca);
      finer.emplace_back(f[1], bc, ab);
      finer.emplace_back(f[2], ca, bc);
      finer.emplace_back(ab, bc, ca);
    }
    faces = std::move(finer);
  }
  TriangleMesh mesh;
  for (const Vector3d& p : unit) mesh.vertices.push_back(radius * p);
  mesh.triangles = std::move(faces);
  return mesh;
}

// Splits every triangle of a sphere mesh that the plane p[axis] = value crosses, so that no
// triangle straddles it (albedo is assigned afterwards). A new vertex keeps p[axis] = value and
// has its other two coordinates rescaled onto the sphere |p| = radius. Splits are cached per edge
// and shared by both neighbours, so a watertight mesh stays watertight.
void SplitSphereByPlane(TriangleMesh& mesh, int axis, double value, double radius) {
  std::vector<int> side(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const double s = mesh.vertices[i][axis] - value;
    side[i] = s > 1e-12 ? 1 : (s < -1e-12 ? -1 : 0);
  }
  std::map<std::pair<int, int>, int> split;
  auto split_vertex = [&](int a, int b) {
    const std::pair<int, int> key = std::minmax(a, b);
    const auto it = split.find(key);
    if (it != split.end()) return it->second;
    const Vector3d& pa = mesh.vertices[key.first];
    const Vector3d& pb = mesh.vertices[key.second];
    const double t = (pa[axis] - value) / (pa[axis] - pb[axis]);
    Vector3d p = pa + t * (pb - pa);
    p[axis] = value;
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    const double scale = std::sqrt(radius * radius - value * value) / std::hypot(p[u], p[w]);
    p[u] *= scale;
    p[w] *= scale;
    const int index = AddVertex(mesh, p);
    split.emplace(key, index);
    return index;
  };
  std::vector<Eigen::Vector3i> result;
  result.reserve(mesh.triangles.size() + mesh.triangles.size() / 8);
  const std::vector<Eigen::Vector3i> triangles = mesh.triangles;
  for (const Eigen::Vector3i& f : triangles) {
    int crossings = 0, crossed_edge = -1, uncrossed_edge = -1;
    for (int e = 0; e < 3; ++e) {
      if (side[f[e]] * side[f[(e + 1) % 3]] < 0) {
        ++crossings;
        crossed_edge = e;
      } else {
        uncrossed_edge = e;
      }
    }
    if (crossings == 0) {
      result.push_back(f);
    } else if (crossings == 1) {
      // The plane passes through the vertex opposite the crossed edge.
      const int a = f[crossed_edge], b = f[(crossed_edge + 1) % 3], o = f[(crossed_edge + 2) % 3];
      const int m = split_vertex(a, b);
      result.emplace_back(a, m, o);
      result.emplace_back(m, b, o);
    } else {
      // One vertex alone on its side: the one opposite the uncrossed edge.
      const int a = f[(uncrossed_edge + 2) % 3], b = f[uncrossed_edge],
                c = f[(uncrossed_edge + 1) % 3];
      const int m_ab = split_vertex(a, b), m_ca = split_vertex(c, a);
      result.emplace_back(a, m_ab, m_ca);
      result.emplace_back(m_ab, b, c);
      result.emplace_back(m_ab, c, m_ca);
    }
  }
  mesh.triangles = std::move(result);
}

// Base colours (linear RGB diffuse reflectance, scenes/README.md "Built-in assets"): triangles
// from `first` on get `colour`; earlier ones without a colour get their NIR albedo as grey.
void PaintFrom(TriangleMesh& mesh, std::size_t first, const Eigen::Vector3f& colour) {
  for (std::size_t t = mesh.base_colour.size(); t < first; ++t)
    mesh.base_colour.push_back(Eigen::Vector3f::Constant(mesh.nir_albedo[t]));
  mesh.base_colour.resize(first);
  mesh.base_colour.resize(mesh.triangles.size(), colour);
}
// Each triangle's colour by its NIR albedo (assets whose parts differ in albedo).
void PaintByAlbedo(TriangleMesh& mesh, float albedo, const Eigen::Vector3f& colour,
                   const Eigen::Vector3f& otherwise) {
  mesh.base_colour.clear();
  for (const float a : mesh.nir_albedo)
    mesh.base_colour.push_back(a == albedo ? colour : otherwise);
}

// ---------------------------------------------------------------------------------------------
// The assets. Dimensions are documented in scenes/README.md; keep the two in step.

TriangleMesh MakePoolWall() {
  constexpr double kWidth = 3.0, kHeight = 2.0, kPitch = 0.125, kGrout = 0.004;
  constexpr float kTile = 0.55f, kGroutAlbedo = 0.35f;
  // Grout lines are centred on the tile pitch; the wall's edges carry half a grout line.
  auto breakpoints = [](double length) {
    std::vector<double> b;
    const int tiles = static_cast<int>(std::lround(length / kPitch));
    for (int k = 0; k < tiles; ++k) {
      const double x0 = k * kPitch - 0.5 * length;
      b.push_back(x0);
      b.push_back(x0 + 0.5 * kGrout);
      b.push_back(x0 + kPitch - 0.5 * kGrout);
    }
    b.push_back(0.5 * length);
    return b;
  };
  TriangleMesh mesh = MakePlanarGrid(breakpoints(kWidth), breakpoints(kHeight), [](int ix, int iy) {
    return (ix % 3 == 1 && iy % 3 == 1) ? kTile : kGroutAlbedo;
  });
  // Pale blue pool tiles, light grey grout.
  PaintByAlbedo(mesh, kTile, Eigen::Vector3f(0.30f, 0.52f, 0.62f),
                Eigen::Vector3f(0.50f, 0.50f, 0.46f));
  return mesh;
}

TriangleMesh MakeBasketball() {
  constexpr double kRadius = 0.119, kSeamHalfWidth = 0.003;
  constexpr float kRubber = 0.35f, kSeam = 0.03f;
  TriangleMesh mesh = MakeIcosphere(kRadius, 5);
  for (int axis = 0; axis < 3; ++axis) {
    SplitSphereByPlane(mesh, axis, kSeamHalfWidth, kRadius);
    SplitSphereByPlane(mesh, axis, -kSeamHalfWidth, kRadius);
  }
  mesh.nir_albedo.clear();
  for (const Eigen::Vector3i& f : mesh.triangles) {
    const Vector3d centroid =
        (mesh.vertices[f[0]] + mesh.vertices[f[1]] + mesh.vertices[f[2]]) / 3.0;
    const bool seam = (centroid.cwiseAbs().array() < kSeamHalfWidth).any();
    mesh.nir_albedo.push_back(seam ? kSeam : kRubber);
  }
  PaintByAlbedo(mesh, kSeam, Eigen::Vector3f(0.03f, 0.03f, 0.03f),
                Eigen::Vector3f(0.60f, 0.18f, 0.04f));  // orange rubber, black seams
  return mesh;
}

TriangleMesh MakeHouse() {
  constexpr double kBodyX = 0.16, kBodyY = 0.10, kBodyZ = 0.12, kRoofY = 0.06, kProud = 0.003;
  constexpr double kWindow = 0.025, kWindowCentreHeight = 0.06, kDoorWidth = 0.03,
                   kDoorHeight = 0.05, kFrontWindowX = 0.05;
  constexpr float kPaint = 0.6f, kDetail = 0.5f;
  // Bounding box: x includes the side windows, z the front windows and door.
  const double ground = 0.5 * (kBodyY + kRoofY), eave = ground - kBodyY, ridge = eave - kRoofY;
  const double front = -0.5 * (kBodyZ - kProud), back = front + kBodyZ,
               mid_z = front + 0.5 * kBodyZ;
  const double hx = 0.5 * kBodyX;

  TriangleMesh mesh;
  // Body and gabled roof as one pentagonal prism along x (profile in (z, y)).
  const std::array<Vector2d, 5> profile = {Vector2d(front, ground), Vector2d(back, ground),
                                           Vector2d(back, eave), Vector2d(mid_z, ridge),
                                           Vector2d(front, eave)};
  std::array<std::array<int, 5>, 2> gable{};
  for (int e = 0; e < 2; ++e) {
    for (int k = 0; k < 5; ++k) {
      gable[e][k] = AddVertex(mesh, Vector3d(e ? hx : -hx, profile[k].y(), profile[k].x()));
    }
  }
  const Vector3d interior(0.0, 0.5 * (ground + eave), mid_z);
  auto face_out = [&](const std::vector<int>& ring) {
    Vector3d c = Vector3d::Zero();
    for (const int i : ring) c += mesh.vertices[i] / static_cast<double>(ring.size());
    return Vector3d(c - interior);
  };
  for (int e = 0; e < 2; ++e) {
    const std::vector<int> ring(gable[e].begin(), gable[e].end());
    AddPolygonFacing(mesh, ring, face_out(ring), kPaint);
  }
  const Eigen::Vector3f cream(0.72f, 0.62f, 0.45f), roof(0.45f, 0.12f, 0.07f);
  PaintFrom(mesh, 0, cream);
  for (int k = 0; k < 5; ++k) {
    const std::vector<int> ring = {gable[0][k], gable[0][(k + 1) % 5], gable[1][(k + 1) % 5],
                                   gable[1][k]};
    const std::size_t first = mesh.triangles.size();
    AddPolygonFacing(mesh, ring, face_out(ring), kPaint);
    PaintFrom(mesh, first, k == 2 || k == 3 ? roof : cream);  // profile edges 2, 3: the roof
  }

  const double window_y = ground - kWindowCentreHeight, w = 0.5 * kWindow;
  const std::size_t windows = mesh.triangles.size();
  for (const double x : {-kFrontWindowX, kFrontWindowX}) {
    AddAlignedBox(mesh, Vector3d(x - w, window_y - w, front - kProud),
                  Vector3d(x + w, window_y + w, front + kEmbed_m), kDetail);
  }
  AddAlignedBox(mesh, Vector3d(-hx - kProud, window_y - w, mid_z - w),
                Vector3d(-hx + kEmbed_m, window_y + w, mid_z + w), kDetail);
  AddAlignedBox(mesh, Vector3d(hx - kEmbed_m, window_y - w, mid_z - w),
                Vector3d(hx + kProud, window_y + w, mid_z + w), kDetail);
  PaintFrom(mesh, windows, Eigen::Vector3f(0.10f, 0.20f, 0.32f));  // blue-grey glass
  const std::size_t door = mesh.triangles.size();
  AddAlignedBox(mesh, Vector3d(-0.5 * kDoorWidth, ground - kDoorHeight, front - kProud),
                Vector3d(0.5 * kDoorWidth, ground, front + kEmbed_m), kDetail);
  PaintFrom(mesh, door, Eigen::Vector3f(0.30f, 0.15f, 0.06f));  // brown door
  return mesh;
}

TriangleMesh MakeRubiksCube() {
  constexpr double kHalfEdge = 0.030, kPitch = 0.020, kHalfSticker = 0.008, kProud = 0.001;
  constexpr float kBody = 0.6f, kSticker = 0.7f;
  TriangleMesh mesh;
  AddAlignedBox(mesh, Vector3d::Constant(-kHalfEdge), Vector3d::Constant(kHalfEdge), kBody);
  PaintFrom(mesh, 0, Eigen::Vector3f(0.02f, 0.02f, 0.02f));  // black body
  // Sticker colours per face: [axis][sign < 0, sign > 0]; -y is up, -z faces the camera.
  const Eigen::Vector3f faces[3][2] = {
      {{0.75f, 0.25f, 0.02f}, {0.50f, 0.03f, 0.03f}},   // x: orange (left), red (right)
      {{0.80f, 0.80f, 0.80f}, {0.75f, 0.65f, 0.03f}},   // y: white (top), yellow (bottom)
      {{0.04f, 0.40f, 0.08f}, {0.02f, 0.08f, 0.45f}}};  // z: green (front), blue (back)
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    for (const double sign : {-1.0, 1.0}) {
      for (int i = -1; i <= 1; ++i) {
        for (int j = -1; j <= 1; ++j) {
          Vector3d lo = Vector3d::Zero(), hi = Vector3d::Zero();
          lo[u] = i * kPitch - kHalfSticker;
          hi[u] = i * kPitch + kHalfSticker;
          lo[w] = j * kPitch - kHalfSticker;
          hi[w] = j * kPitch + kHalfSticker;
          const double inner = sign * (kHalfEdge - kEmbed_m), outer = sign * (kHalfEdge + kProud);
          lo[axis] = std::min(inner, outer);
          hi[axis] = std::max(inner, outer);
          const std::size_t first = mesh.triangles.size();
          AddAlignedBox(mesh, lo, hi, kSticker);
          PaintFrom(mesh, first, faces[axis][sign > 0 ? 1 : 0]);
        }
      }
    }
  }
  return mesh;
}

TriangleMesh MakeTrophyStand() {
  constexpr double kBaseX = 0.20, kBaseY = 0.02, kBaseZ = 0.12;
  constexpr double kWallX = 0.01, kWallY = 0.15, kWallZ = 0.10;
  constexpr double kPlateX = 0.12, kPlateLength = 0.09, kPlateThickness = 0.006;
  constexpr double kTilt_rad = 20.0 * kPi / 180.0;
  // The plate's bottom face centre sits this far below the base's top, in a slot: with the tilt
  // even the higher (front) edge of its bottom face stays 1 mm inside the base: no visible gap.
  constexpr double kPlateSink = 0.002;
  constexpr float kAlbedo = 0.6f;
  const double bottom = 0.5 * (kBaseY + kWallY), base_top = bottom - kBaseY, top = -bottom;
  const double hx = 0.5 * kBaseX;

  TriangleMesh mesh;
  AddAlignedBox(mesh, Vector3d(-hx, base_top, -0.5 * kBaseZ), Vector3d(hx, bottom, 0.5 * kBaseZ),
                kAlbedo);
  AddAlignedBox(mesh, Vector3d(-hx, top, -0.5 * kWallZ),
                Vector3d(-hx + kWallX, base_top + kEmbed_m, 0.5 * kWallZ), kAlbedo);
  AddAlignedBox(mesh, Vector3d(hx - kWallX, top, -0.5 * kWallZ),
                Vector3d(hx, base_top + kEmbed_m, 0.5 * kWallZ), kAlbedo);
  // Plate axes: x; along its length (up, leaning back: top edge further from the camera); and
  // through its thickness (its front face looks toward -z and slightly up).
  const double c = std::cos(kTilt_rad), s = std::sin(kTilt_rad);
  const Vector3d along(0.0, -c, s), through(0.0, s, c);
  Eigen::Matrix3d axes;
  axes.col(0) = Vector3d::UnitX();
  axes.col(1) = along;
  axes.col(2) = through;
  const Vector3d bottom_centre(0.0, base_top + kPlateSink, 0.0);
  AddOrientedBox(mesh, bottom_centre + 0.5 * kPlateLength * along, axes,
                 Vector3d(0.5 * kPlateX, 0.5 * kPlateLength, 0.5 * kPlateThickness), kAlbedo);
  return mesh;
}

TriangleMesh MakeCementBrick() {
  constexpr double kHalfX = 0.10, kHalfY = 0.03, kHalfZ = 0.05;
  constexpr double kFrogHalfX = 0.06, kFrogHalfZ = 0.025, kFrogDepth = 0.01;
  constexpr float kAlbedo = 0.35f;
  const double top = -kHalfY, bottom = kHalfY, frog_floor = top + kFrogDepth;
  // Corner k of each rectangle in (x, z): (-,-), (+,-), (+,+), (-,+).
  constexpr std::array<std::array<double, 2>, 4> kSigns = {
      {{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}};
  TriangleMesh mesh;
  std::array<int, 4> outer_top{}, outer_bottom{}, inner_top{}, inner_floor{};
  for (int k = 0; k < 4; ++k) {
    const double sx = kSigns[k][0], sz = kSigns[k][1];
    outer_top[k] = AddVertex(mesh, Vector3d(sx * kHalfX, top, sz * kHalfZ));
    outer_bottom[k] = AddVertex(mesh, Vector3d(sx * kHalfX, bottom, sz * kHalfZ));
    inner_top[k] = AddVertex(mesh, Vector3d(sx * kFrogHalfX, top, sz * kFrogHalfZ));
    inner_floor[k] = AddVertex(mesh, Vector3d(sx * kFrogHalfX, frog_floor, sz * kFrogHalfZ));
  }
  // Outward direction of the side through corners k, k+1: -z, +x, +z, -x.
  const std::array<Vector3d, 4> side_out = {-Vector3d::UnitZ(), Vector3d::UnitX(),
                                            Vector3d::UnitZ(), -Vector3d::UnitX()};
  const Vector3d up = -Vector3d::UnitY();
  AddPolygonFacing(mesh, std::vector<int>(outer_bottom.begin(), outer_bottom.end()), -up, kAlbedo);
  AddPolygonFacing(mesh, std::vector<int>(inner_floor.begin(), inner_floor.end()), up, kAlbedo);
  for (int k = 0; k < 4; ++k) {
    const int n = (k + 1) % 4;
    AddPolygonFacing(mesh, {outer_top[k], outer_top[n], outer_bottom[n], outer_bottom[k]},
                     side_out[k], kAlbedo);
    AddPolygonFacing(mesh, {outer_top[k], outer_top[n], inner_top[n], inner_top[k]}, up, kAlbedo);
    // The frog's walls face into the recess, i.e. opposite to the brick's side.
    AddPolygonFacing(mesh, {inner_top[k], inner_top[n], inner_floor[n], inner_floor[k]},
                     -side_out[k], kAlbedo);
  }
  return mesh;
}

TriangleMesh MakeCoffeeMug() {
  constexpr double kOuter = 0.041, kInner = 0.037, kHeight = 0.095, kFloor = 0.006;
  constexpr double kMajor = 0.030, kTube = 0.007;
  // The handle's two ends continue straight into the wall to this distance from the mug's axis,
  // where their end caps lie wholly inside the 4 mm wall (radial 0.039..0.0396 m).
  constexpr double kStubEnd = 0.039;
  constexpr int kAround = 128, kTubeAround = 32, kHandleSteps = 48;
  constexpr float kCeramic = 0.8f;
  // The bounding box spans x from the wall (-kOuter) to the handle (kOuter + kMajor + kTube).
  const double axis_x = -0.5 * (kMajor + kTube);
  const double bottom = 0.5 * kHeight;

  TriangleMesh mesh;
  AddLathe(mesh, Vector3d(axis_x, bottom, 0.0),
           {{0.0, 0.0},
            {kOuter, 0.0},
            {kOuter, kHeight},
            {kInner, kHeight},
            {kInner, kFloor},
            {0.0, kFloor}},
           kAround, 1.0, 1.0, kCeramic);

  // Handle: a tube swept along the half circle of radius kMajor in the plane z = 0, centred on
  // the outer wall at mid-height, from its lower end (phi = +90 deg, +y) round the +x side to its
  // upper end (phi = -90 deg). Frame per point: u = radial, v = +z, u x v = tangent of travel.
  const Vector3d centre(axis_x + kOuter, 0.0, 0.0);
  auto ring_at = [&](const Vector3d& on_path, const Vector3d& u) {
    std::vector<Vector3d> ring;
    for (int a = 0; a < kTubeAround; ++a) {
      const double psi = 2.0 * kPi * a / kTubeAround;
      ring.push_back(on_path + kTube * (std::cos(psi) * u + std::sin(psi) * Vector3d::UnitZ()));
    }
    return ring;
  };
  std::vector<std::vector<Vector3d>> rings;
  const Vector3d lower_end(axis_x + kStubEnd, kMajor, 0.0),
      upper_end(axis_x + kStubEnd, -kMajor, 0.0);
  rings.push_back(ring_at(lower_end, Vector3d::UnitY()));
  for (int j = 0; j <= kHandleSteps; ++j) {
    const double phi = 0.5 * kPi - kPi * j / kHandleSteps;
    const Vector3d radial(std::cos(phi), std::sin(phi), 0.0);
    rings.push_back(ring_at(centre + kMajor * radial, radial));
  }
  rings.push_back(ring_at(upper_end, -Vector3d::UnitY()));
  AddRingStack(mesh, rings, lower_end, upper_end, kCeramic);
  return mesh;
}

TriangleMesh MakeBlackRubberShoe() {
  constexpr double kLength = 0.29, kWidth = 0.10, kHeight = 0.12, kSoleHeight = 0.03;
  constexpr double kSemiX = 0.14, kSemiY = 0.07, kSemiZ = 0.045;
  constexpr double kCollarRadius = 0.04, kCollarX = -0.09;
  constexpr int kAround = 128, kLatitudes = 24;
  constexpr float kRubber = 0.02f;
  const double ground = 0.5 * kHeight, sole_top = ground - kSoleHeight;

  TriangleMesh mesh;
  AddAlignedBox(mesh, Vector3d(-0.5 * kLength, sole_top, -0.5 * kWidth),
                Vector3d(0.5 * kLength, ground, 0.5 * kWidth), kRubber);
  // Upper: half ellipsoid on the sole, with a vertical skirt reaching kEmbed_m into the sole so
  // that its flat base is not coplanar with the sole's top. Profile in (unit radius, h).
  std::vector<Vector2d> upper = {{0.0, -kEmbed_m}, {1.0, -kEmbed_m}};
  for (int i = 0; i < kLatitudes; ++i) {
    const double theta = 0.5 * kPi * i / kLatitudes;
    upper.emplace_back(std::cos(theta), kSemiY * std::sin(theta));
  }
  upper.emplace_back(0.0, kSemiY);
  AddLathe(mesh, Vector3d(0.0, sole_top, 0.0), upper, kAround, kSemiX, kSemiZ, kRubber);
  // Ankle collar: from inside the sole up to the shoe's full height.
  AddCylinder(mesh, Vector3d(kCollarX, sole_top + kEmbed_m, 0.0), kCollarRadius,
              kHeight - kSoleHeight + kEmbed_m, 96, kRubber);
  return mesh;
}

TriangleMesh MakeTablePlant() {
  constexpr double kTopRadius = 0.06, kBottomRadius = 0.045, kPotHeight = 0.09;
  constexpr int kLeaves = 40, kLeafSegments = 24;
  constexpr double kLeafWidth = 0.02, kLeafThickness = 0.0005;
  constexpr float kPot = 0.4f, kLeaf = 0.45f;
  constexpr std::uint64_t kSeed = 0x7461626c65ULL;  // "table"

  TriangleMesh mesh;
  // Built with the pot's bottom centre at the origin, then centred on the bounding box.
  AddLathe(mesh, Vector3d::Zero(),
           {{0.0, 0.0}, {kBottomRadius, 0.0}, {kTopRadius, kPotHeight}, {0.0, kPotHeight}}, 96, 1.0,
           1.0, kPot);
  const double rim_y = -kPotHeight;
  const RandomStream stream(HashCounters(kSeed));
  for (int leaf = 0; leaf < kLeaves; ++leaf) {
    auto u = [&](int k) { return stream.Uniform(static_cast<std::uint64_t>(8 * leaf + k)); };
    // Leaf base: within 2 cm of the axis, 0..6 cm above the rim (a stem we do not model).
    const double base_r = 0.02 * std::sqrt(u(0)), base_phi = 2.0 * kPi * u(1);
    const Vector3d base(base_r * std::cos(base_phi), rim_y - 0.06 * u(2),
                        base_r * std::sin(base_phi));
    // Direction: azimuth stratified over the leaves, elevation 15..75 deg, roll +-30 deg about the
    // leaf's axis (0 = blade horizontal across).
    const double azimuth = 2.0 * kPi * (leaf + u(3)) / kLeaves;
    const double elevation = (15.0 + 60.0 * u(4)) * kPi / 180.0;
    const double length = 0.05 + 0.03 * u(5);
    const double roll = (-30.0 + 60.0 * u(6)) * kPi / 180.0;
    const Vector3d along(std::cos(elevation) * std::cos(azimuth), -std::sin(elevation),
                         std::cos(elevation) * std::sin(azimuth));
    const Vector3d flat_across(-std::sin(azimuth), 0.0, std::cos(azimuth));
    const Vector3d across =
        std::cos(roll) * flat_across + std::sin(roll) * along.cross(flat_across);
    const Vector3d normal = along.cross(across);  // (along, across, normal) is right-handed
    const Vector3d centre = base + 0.5 * length * along;
    std::array<std::vector<Vector3d>, 2> faces;
    for (int f = 0; f < 2; ++f) {
      const double offset = (f == 0 ? -0.5 : 0.5) * kLeafThickness;
      for (int a = 0; a < kLeafSegments; ++a) {
        const double psi = 2.0 * kPi * a / kLeafSegments;
        faces[f].push_back(centre + offset * normal + 0.5 * length * std::cos(psi) * along +
                           0.5 * kLeafWidth * std::sin(psi) * across);
      }
    }
    const double half_thickness = 0.5 * kLeafThickness;
    AddRingStack(mesh, {faces[0], faces[1]}, centre - half_thickness * normal,
                 centre + half_thickness * normal, kLeaf);
  }
  CentreOnBounds(mesh);
  return mesh;
}

// Grid line k of the checkerboard including its margin (k = 0 .. squares + 2), centred on 0.
double CheckerboardLine(int k, int squares) {
  return (k - 0.5 * (squares + 2)) * kCheckerboardSquare_m;
}

TriangleMesh MakeCheckerboard() {
  constexpr float kBlack = 0.05f, kWhite = 0.9f;
  std::vector<double> xs, ys;
  for (int k = 0; k <= kCheckerboardSquaresX + 2; ++k) {
    xs.push_back(CheckerboardLine(k, kCheckerboardSquaresX));
  }
  for (int k = 0; k <= kCheckerboardSquaresY + 2; ++k) {
    ys.push_back(CheckerboardLine(k, kCheckerboardSquaresY));
  }
  TriangleMesh mesh = MakePlanarGrid(xs, ys, [](int ix, int iy) {
    const int i = ix - 1, j = iy - 1;  // square index; the margin is outside 0..squares-1
    const bool in_pattern =
        i >= 0 && i < kCheckerboardSquaresX && j >= 0 && j < kCheckerboardSquaresY;
    return (in_pattern && (i + j) % 2 == 0) ? kBlack : kWhite;
  });
  PaintByAlbedo(mesh, kBlack, Eigen::Vector3f::Constant(0.03f), Eigen::Vector3f::Constant(0.80f));
  return mesh;
}

struct AssetEntry {
  const char* name;
  TriangleMesh (*make)();
};

constexpr std::array<AssetEntry, 10> kAssets = {{
    {"pool_wall", MakePoolWall},
    {"basketball", MakeBasketball},
    {"house", MakeHouse},
    {"rubiks_cube", MakeRubiksCube},
    {"trophy_stand", MakeTrophyStand},
    {"cement_brick", MakeCementBrick},
    {"coffee_mug", MakeCoffeeMug},
    {"black_rubber_shoe", MakeBlackRubberShoe},
    {"table_plant", MakeTablePlant},
    {"checkerboard", MakeCheckerboard},
}};

}  // namespace

std::vector<std::string> BuiltinAssetNames() {
  std::vector<std::string> names;
  for (const AssetEntry& entry : kAssets) names.emplace_back(entry.name);
  return names;
}

TriangleMesh MakeBuiltinAsset(const std::string& name) {
  for (const AssetEntry& entry : kAssets) {
    if (name == entry.name) return entry.make();
  }
  std::ostringstream message;
  message << "unknown built-in asset '" << name << "'; valid names are:";
  for (const AssetEntry& entry : kAssets) message << ' ' << entry.name;
  throw InputError(message.str());
}

std::vector<Eigen::Vector3d> CheckerboardInnerCorners() {
  std::vector<Eigen::Vector3d> corners;
  for (int j = 0; j + 1 < kCheckerboardSquaresY; ++j) {
    for (int i = 0; i + 1 < kCheckerboardSquaresX; ++i) {
      // Inner corner (i, j) is grid line i + 2 (margin line, pattern edge, then inner lines).
      corners.emplace_back(CheckerboardLine(i + 2, kCheckerboardSquaresX),
                           CheckerboardLine(j + 2, kCheckerboardSquaresY), 0.0);
    }
  }
  return corners;
}

}  // namespace aquatof
