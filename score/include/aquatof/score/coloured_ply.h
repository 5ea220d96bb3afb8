#pragma once
// A PLY mesh with its per-vertex colours (the heatmap of WriteHeatmapPly, or any PLY with vertex
// red/green/blue), for the snapshot renderer. core's ReadPly reads the geometry and skips the
// colours; this reads both.
#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "aquatof/core/mesh.h"

namespace aquatof {

using Rgb8 = Eigen::Matrix<unsigned char, 3, 1>;

struct ColouredMesh {
  TriangleMesh mesh;
  // One per vertex, or empty when the file has no vertex colours.
  std::vector<Rgb8> colours;
};

// The geometry as ReadPly reads it (ASCII or binary little-endian, same checks and errors), and
// the vertex properties red, green and blue (the names "r", "g", "b" and "diffuse_red", ... too)
// when all three are present: integer types clamped to [0, 255], float types in [0, 1] scaled by
// 255 and rounded. Throws InputError naming the file when the colours cannot be read: only some of
// the three present, a list-valued vertex property, or an element before the vertices that has
// list properties in a binary file.
ColouredMesh ReadColouredPly(const std::filesystem::path& path);

}  // namespace aquatof
