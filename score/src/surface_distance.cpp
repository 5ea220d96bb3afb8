#include "surface_distance.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#pragma GCC diagnostic ignored "-Wcast-align"
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#pragma GCC diagnostic pop

namespace aquatof::score_internal {

namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point ToCgal(const Eigen::Vector3d& p) {
  return Point(p.x(), p.y(), p.z());
}
Eigen::Vector3d FromCgal(const Point& p) {
  return Eigen::Vector3d(p.x(), p.y(), p.z());
}

// Welded vertex ids: vertices at exactly the same position share one (-0.0 equals +0.0).
std::vector<int> WeldExact(const std::vector<Eigen::Vector3d>& vertices) {
  std::vector<int> order(vertices.size());
  std::iota(order.begin(), order.end(), 0);
  const auto less = [&](int a, int b) {
    const Eigen::Vector3d& p = vertices[static_cast<std::size_t>(a)];
    const Eigen::Vector3d& q = vertices[static_cast<std::size_t>(b)];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> welded(vertices.size(), 0);
  int id = -1;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t v = static_cast<std::size_t>(order[i]);
    if (i == 0 || vertices[v] != vertices[static_cast<std::size_t>(order[i - 1])]) ++id;
    welded[v] = id;
  }
  return welded;
}

}  // namespace

struct SurfaceDistance::Impl {
  std::vector<Triangle> triangles;                    // the non-degenerate ones
  std::vector<Eigen::Vector3d> face_normals;          // unit, per kept triangle
  std::vector<std::array<int, 3>> welded;             // welded vertex ids per kept triangle
  std::vector<Eigen::Vector3d> vertex_pseudonormals;  // per welded vertex, unit
  std::vector<std::array<Eigen::Vector3d, 3>> edge_pseudonormals;  // edge k: vertex k to k+1
  Tree tree;

  // The normal of the feature of triangle t that `point` (on the triangle) lies on.
  Eigen::Vector3d FeatureNormal(std::size_t t, const Eigen::Vector3d& point) const {
    const Triangle& triangle = triangles[t];
    const Eigen::Vector3d a = FromCgal(triangle.vertex(0));
    const Eigen::Vector3d b = FromCgal(triangle.vertex(1));
    const Eigen::Vector3d c = FromCgal(triangle.vertex(2));
    // Barycentric coordinates (Ericson, Real-Time Collision Detection, 3.4).
    const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = point - a;
    const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1);
    const double d20 = v2.dot(v0), d21 = v2.dot(v1);
    const double denominator = d00 * d11 - d01 * d01;
    const double wb = (d11 * d20 - d01 * d21) / denominator;
    const double wc = (d00 * d21 - d01 * d20) / denominator;
    const std::array<double, 3> w = {1.0 - wb - wc, wb, wc};
    constexpr double kOnBoundary = 1e-9;  // barycentric coordinates are scale-free
    int zeros = 0;
    int zero_vertex = 0;
    for (int k = 0; k < 3; ++k) {
      if (w[static_cast<std::size_t>(k)] <= kOnBoundary) {
        ++zeros;
        zero_vertex = k;
      }
    }
    if (zeros == 0) return face_normals[t];
    if (zeros == 1) return edge_pseudonormals[t][static_cast<std::size_t>((zero_vertex + 1) % 3)];
    const std::size_t corner =
        static_cast<std::size_t>(std::distance(w.begin(), std::max_element(w.begin(), w.end())));
    return vertex_pseudonormals[static_cast<std::size_t>(welded[t][corner])];
  }
};

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const std::vector<int> welded_ids = WeldExact(mesh.vertices);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double norm = cross.norm();
    if (!(norm > 0) || !std::isfinite(norm)) continue;
    const std::array<int, 3> w = {welded_ids[static_cast<std::size_t>(t[0])],
                                  welded_ids[static_cast<std::size_t>(t[1])],
                                  welded_ids[static_cast<std::size_t>(t[2])]};
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    m.triangles.emplace_back(ToCgal(a), ToCgal(b), ToCgal(c));
    m.face_normals.push_back(cross / norm);
    m.welded.push_back(w);
  }
  const std::size_t n = m.triangles.size();
  const int num_welded =
      welded_ids.empty() ? 0 : *std::max_element(welded_ids.begin(), welded_ids.end()) + 1;

  // Vertex pseudonormals: incident face normals weighted by the incident angle.
  m.vertex_pseudonormals.assign(static_cast<std::size_t>(num_welded), Eigen::Vector3d::Zero());
  // Edge pseudonormals: the sum of the normals of the faces sharing the (welded) edge.
  struct EdgeUse {
    std::pair<int, int> key;
    std::size_t triangle;
    int k;
  };
  std::vector<EdgeUse> edges;
  edges.reserve(3 * n);
  for (std::size_t t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = FromCgal(m.triangles[t].vertex(k));
      const Eigen::Vector3d e1 = FromCgal(m.triangles[t].vertex((k + 1) % 3)) - p;
      const Eigen::Vector3d e2 = FromCgal(m.triangles[t].vertex((k + 2) % 3)) - p;
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      m.vertex_pseudonormals[static_cast<std::size_t>(m.welded[t][static_cast<std::size_t>(k)])] +=
          angle * m.face_normals[t];
      const int i = m.welded[t][static_cast<std::size_t>(k)];
      const int j = m.welded[t][static_cast<std::size_t>((k + 1) % 3)];
      edges.push_back({{std::min(i, j), std::max(i, j)}, t, k});
    }
  }
  for (Eigen::Vector3d& normal : m.vertex_pseudonormals) {
    const double norm = normal.norm();
    if (norm > 0) normal /= norm;
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeUse& a, const EdgeUse& b) {
    if (a.key != b.key) return a.key < b.key;
    return a.triangle != b.triangle ? a.triangle < b.triangle : a.k < b.k;
  });
  m.edge_pseudonormals.resize(n);
  for (std::size_t begin = 0; begin < edges.size();) {
    std::size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < edges.size() && edges[end].key == edges[begin].key) {
      sum += m.face_normals[edges[end].triangle];
      ++end;
    }
    const double norm = sum.norm();
    // Two opposite faces (a zero-thickness sheet) have no defined side at their common edge:
    // fall back to each triangle's own normal.
    for (std::size_t e = begin; e < end; ++e) {
      m.edge_pseudonormals[edges[e].triangle][static_cast<std::size_t>(edges[e].k)] =
          norm > 1e-12 ? Eigen::Vector3d(sum / norm) : m.face_normals[edges[e].triangle];
    }
    begin = end;
  }

  if (n > 0) {
    m.tree.insert(m.triangles.cbegin(), m.triangles.cend());
    // Build the tree and its distance accelerator now, so that later const queries from many
    // threads only read.
    m.tree.build();
    m.tree.accelerate_distance_queries();
  }
}

SurfaceDistance::~SurfaceDistance() = default;

bool SurfaceDistance::empty() const {
  return impl_->triangles.empty();
}

ClosestPoint SurfaceDistance::Closest(const Eigen::Vector3d& query) const {
  const Impl& m = *impl_;
  const auto [point, id] = m.tree.closest_point_and_primitive(ToCgal(query));
  const std::size_t t = static_cast<std::size_t>(id - m.triangles.cbegin());
  ClosestPoint result;
  result.point = FromCgal(point);
  result.face_normal = m.face_normals[t];
  const Eigen::Vector3d offset = query - result.point;
  result.distance = offset.norm();
  const Eigen::Vector3d normal = m.FeatureNormal(t, result.point);
  result.signed_distance = offset.dot(normal) < 0 ? -result.distance : result.distance;
  return result;
}

bool SurfaceDistance::AnyWithin(const Eigen::Vector3d& query, double radius) const {
  // A triangle within the radius intersects the cube of half side `radius` round the query, so no
  // triangle in that cube (the AABB tree's quick test) means none within the radius; otherwise
  // the exact distance decides (a local search: some triangle is within sqrt(3) radius). (CGAL's
  // sphere-triangle test is not usable here: it treats the sphere as a surface, so a triangle
  // inside the ball does not count.)
  const Kernel::Iso_cuboid_3 cube(query.x() - radius, query.y() - radius, query.z() - radius,
                                  query.x() + radius, query.y() + radius, query.z() + radius);
  if (!impl_->tree.do_intersect(cube)) return false;
  return Distance(query) <= radius;
}

double SurfaceDistance::Distance(const Eigen::Vector3d& query) const {
  return std::sqrt(impl_->tree.squared_distance(ToCgal(query)));
}

}  // namespace aquatof::score_internal
