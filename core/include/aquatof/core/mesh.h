#pragma once
// Triangle meshes with a per-triangle NIR albedo, and PLY I/O.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <vector>

#include "aquatof/core/rigid.h"

namespace aquatof {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;   // metres, in the mesh's frame
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise seen from outside
  std::vector<float> nir_albedo;           // one per triangle, in [0, 1]

  std::size_t num_triangles() const { return triangles.size(); }
  // Appends `other` transformed by dst_from_other (this mesh's frame <- other's frame).
  void Append(const TriangleMesh& other, const Rigid3& dst_from_other = Rigid3{});
  void Transform(const Rigid3& dst_from_src);
  void SetUniformAlbedo(float albedo);
  Eigen::AlignedBox3d Bounds() const;
  double SurfaceArea() const;
  // Throws RuntimeError if indices are out of range, the albedo count differs from the triangle
  // count, an albedo is outside [0, 1], or a vertex is not finite. `what` names the mesh.
  void Check(const std::string& what) const;
};

// Binary little-endian PLY: vertex (double x, y, z), face (uchar count, int indices) with a float
// face property nir_albedo. Written to a temporary sibling and renamed.
void WritePlyBinary(const std::filesystem::path& path, const TriangleMesh& mesh);
// Reads ASCII or binary little-endian PLY with float or double vertex coordinates and triangle
// (or polygon, fan-triangulated) faces; nir_albedo is read when present (else 0.5).
// Throws InputError naming the file on malformed input.
TriangleMesh ReadPly(const std::filesystem::path& path);

}  // namespace aquatof
