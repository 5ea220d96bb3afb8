#pragma once
// Built-in procedural test objects (the thesis's objects, Anwer 2017, Table 3.4), referenced as
// "builtin:NAME" in a scene file. Every asset is in metres, in an object frame with the camera
// convention (+x right, +y down, +z forward; "up" is -y and the front faces -z), with its origin
// at the centre of its axis-aligned bounding box. Closed solids are watertight with outward
// normals. scenes/README.md ("Built-in assets") documents each asset's dimensions, parts and
// per-triangle NIR albedo (~850 nm).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "aquatof/core/mesh.h"

namespace aquatof {

// builtin:checkerboard: kCheckerboardSquaresX x kCheckerboardSquaresY squares with a white margin
// of one square all round; square (0, 0) (most negative x and y) is black.
inline constexpr double kCheckerboardSquare_m = 0.030;
inline constexpr int kCheckerboardSquaresX = 7, kCheckerboardSquaresY = 8;

// The names accepted after "builtin:" in a scene file, in a fixed order.
std::vector<std::string> BuiltinAssetNames();

// Builds the named asset; deterministic (identical bytes on every call and platform with IEEE
// doubles). Throws InputError listing the valid names if `name` is unknown.
TriangleMesh MakeBuiltinAsset(const std::string& name);

// The (kCheckerboardSquaresX - 1) x (kCheckerboardSquaresY - 1) = 42 inner corners of
// builtin:checkerboard in its object frame (z = 0), row-major: corner (i, j), i along +x and j
// along +y, at index j * (kCheckerboardSquaresX - 1) + i. They coincide exactly with mesh
// vertices.
std::vector<Eigen::Vector3d> CheckerboardInnerCorners();

}  // namespace aquatof
