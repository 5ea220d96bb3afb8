#pragma once
// Analytic truth meshes and point sets for the scorer's tests: a square, an icosphere, an
// axis-aligned box with per-face (unwelded) vertices, a sharp wedge, and uniform samples on a
// box's surface. Every mesh is oriented counter-clockwise seen from outside; the builders check
// that against the solid's interior point (a fatal test failure if not).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "aquatof/core/mesh.h"
#include "aquatof/core/rng.h"

namespace aquatof::score_test {

constexpr double kPi = 3.14159265358979323846;

inline Eigen::Vector3d FaceNormal(const TriangleMesh& mesh, std::size_t t) {
  const Eigen::Vector3i& f = mesh.triangles[t];
  const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(f[0])];
  const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(f[1])];
  const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(f[2])];
  return (b - a).cross(c - a).normalized();
}

inline Eigen::Vector3d Centroid(const TriangleMesh& mesh, std::size_t t) {
  const Eigen::Vector3i& f = mesh.triangles[t];
  return (mesh.vertices[static_cast<std::size_t>(f[0])] +
          mesh.vertices[static_cast<std::size_t>(f[1])] +
          mesh.vertices[static_cast<std::size_t>(f[2])]) /
         3.0;
}

// Flips every triangle whose normal points toward `interior` (a point inside the convex solid).
inline void OrientOutward(TriangleMesh* mesh, const Eigen::Vector3d& interior) {
  for (std::size_t t = 0; t < mesh->triangles.size(); ++t) {
    if (FaceNormal(*mesh, t).dot(Centroid(*mesh, t) - interior) < 0) {
      std::swap(mesh->triangles[t][1], mesh->triangles[t][2]);
    }
  }
}

inline TriangleMesh PointSet(const std::vector<Eigen::Vector3d>& points) {
  TriangleMesh mesh;
  mesh.vertices = points;
  return mesh;
}

// The rectangle [x0, x1] x [y0, y1] in the plane z = 0, two triangles, normal +z.
inline TriangleMesh Rectangle(double x0, double x1, double y0, double y1) {
  TriangleMesh mesh;
  mesh.vertices = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.SetUniformAlbedo(0.5f);
  return mesh;
}

// An icosahedron subdivided `level` times (each triangle into 4, midpoints pushed to the sphere),
// every vertex exactly at `radius` from the origin (to rounding).
inline TriangleMesh Icosphere(double radius, int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Eigen::Vector3d& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    const auto mid = [&](int a, int b) {
      const std::pair<int, int> key(std::min(a, b), std::max(a, b));
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> next;
    for (const Eigen::Vector3i& tri : f) {
      const int ab = mid(tri[0], tri[1]), bc = mid(tri[1], tri[2]), ca = mid(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriangleMesh mesh;
  for (const Eigen::Vector3d& p : v) mesh.vertices.push_back(radius * p);
  mesh.triangles = f;
  mesh.SetUniformAlbedo(0.5f);
  OrientOutward(&mesh, Eigen::Vector3d::Zero());
  return mesh;
}

// R - (the smallest distance of a face's plane from the centre) of an icosphere of radius R: the
// polyhedron lies between the balls of radius R - e and R.
inline double TessellationError(const TriangleMesh& sphere, double radius) {
  double h_min = radius;
  for (std::size_t t = 0; t < sphere.triangles.size(); ++t) {
    h_min = std::min(h_min, FaceNormal(sphere, t).dot(
                                sphere.vertices[static_cast<std::size_t>(sphere.triangles[t][0])]));
  }
  return radius - h_min;
}

// The axis-aligned box centred on the origin with half extents h: 6 faces of 2 triangles, each
// face with its own 4 vertices (24 in all, none shared), as glTF flat-shaded meshes come.
inline TriangleMesh Box(const Eigen::Vector3d& h) {
  TriangleMesh mesh;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const int base = static_cast<int>(mesh.vertices.size());
      for (const auto& [su, sw] : std::array<std::pair<double, double>, 4>{
               {{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}}) {
        Eigen::Vector3d p;
        p[axis] = side * h[axis];
        p[u] = su * h[u];
        p[w] = sw * h[w];
        mesh.vertices.push_back(p);
      }
      mesh.triangles.push_back({base, base + 1, base + 2});
      mesh.triangles.push_back({base, base + 2, base + 3});
    }
  }
  mesh.SetUniformAlbedo(0.5f);
  OrientOutward(&mesh, Eigen::Vector3d::Zero());
  return mesh;
}

// A triangular prism with a sharp edge along y through the origin: its cross-section in the xz
// plane is the triangle (0, 0), (length, +spread), (length, -spread), extruded over |y| <= half_y.
// The two long faces meet at the origin's edge at an angle of 2 atan(spread / length): their
// normals are almost opposite, so the side of a point beyond that edge is decided only by the
// edge's pseudonormal.
inline TriangleMesh Wedge(double length, double spread, double half_y) {
  TriangleMesh mesh;
  for (const double y : {-half_y, half_y}) {
    mesh.vertices.push_back({0, y, 0});
    mesh.vertices.push_back({length, y, spread});
    mesh.vertices.push_back({length, y, -spread});
  }
  // Vertices 0-2 at -half_y (A, B, C), 3-5 at +half_y.
  mesh.triangles = {{0, 1, 2}, {3, 5, 4},   // caps
                    {0, 3, 4}, {0, 4, 1},   // top face A-B
                    {0, 2, 5}, {0, 5, 3},   // bottom face A-C
                    {1, 4, 5}, {1, 5, 2}};  // back face B-C at x = length
  mesh.SetUniformAlbedo(0.5f);
  OrientOutward(&mesh, Eigen::Vector3d(0.7 * length, 0, 0));
  return mesh;
}

// n points uniform on the surface of the box of half extents h (faces picked by area), from the
// counter-based stream `seed`.
inline std::vector<Eigen::Vector3d> SampleBoxSurface(const Eigen::Vector3d& h, int n,
                                                     std::uint64_t seed) {
  const RandomStream random(seed);
  const std::array<double, 3> area = {h[1] * h[2], h[0] * h[2], h[0] * h[1]};
  const double total = area[0] + area[1] + area[2];
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const std::uint64_t k = 4 * static_cast<std::uint64_t>(i);
    const double pick = random.Uniform(k) * total;
    const int axis = pick < area[0] ? 0 : (pick < area[0] + area[1] ? 1 : 2);
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    Eigen::Vector3d p;
    p[axis] = random.Uniform(k + 1) < 0.5 ? -h[axis] : h[axis];
    p[u] = (2 * random.Uniform(k + 2) - 1) * h[u];
    p[w] = (2 * random.Uniform(k + 3) - 1) * h[w];
    points.push_back(p);
  }
  return points;
}

// A unit vector uniform on the sphere from uniforms a, b in [0, 1).
inline Eigen::Vector3d UnitFromUniforms(double a, double b) {
  const double z = 2 * a - 1;
  const double phi = 2 * kPi * b;
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

}  // namespace aquatof::score_test
