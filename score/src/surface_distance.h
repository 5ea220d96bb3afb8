#pragma once
// Closest points on a triangle mesh (the only place CGAL is included: surface_distance.cpp, to
// keep its long compile times in one translation unit).
#include <Eigen/Core>
#include <cstddef>
#include <memory>

#include "aquatof/core/mesh.h"

namespace aquatof::score_internal {

struct ClosestPoint {
  Eigen::Vector3d point;        // on the surface
  Eigen::Vector3d face_normal;  // unit normal of the closest triangle (counter-clockwise)
  // (query - point) . n with n the normal of the closest feature (face, or the angle-weighted
  // pseudonormal of an edge or vertex), times the Euclidean distance: the signed distance.
  double signed_distance = 0;
  double distance = 0;  // Euclidean, >= 0
};

// An AABB tree over the triangles of non-zero area of a mesh. Const queries are thread-safe.
class SurfaceDistance {
 public:
  // Keeps no reference to `mesh`. Triangles of zero area are left out; with none left,
  // empty() is true and Closest must not be called.
  explicit SurfaceDistance(const TriangleMesh& mesh);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;

  bool empty() const;
  ClosestPoint Closest(const Eigen::Vector3d& query) const;
  // The Euclidean distance only (no sign): cheaper.
  double Distance(const Eigen::Vector3d& query) const;
  // Whether some triangle is within `radius` of `query` (Distance(query) <= radius), stopping at
  // the first one found: much cheaper than Distance for queries far from the surface.
  bool AnyWithin(const Eigen::Vector3d& query, double radius) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aquatof::score_internal
