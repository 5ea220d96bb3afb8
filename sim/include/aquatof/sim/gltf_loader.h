#pragma once
// glTF 2.0 (.gltf JSON or .glb binary) geometry import for scenes.
#include <filesystem>

#include "aquatof/core/mesh.h"

namespace aquatof {

// Loads every triangle primitive (TRIANGLES; TRIANGLE_STRIP and TRIANGLE_FAN are converted) of
// every mesh instanced by the nodes of the default scene (else scene 0, else every root node),
// with the node hierarchy's transforms applied, merged into one mesh in the glTF file's own frame
// (glTF units are metres, so the result is in metres; ObjectFromGltf() below turns it into the
// camera convention). Node transforms with a negative determinant have their triangles' winding
// flipped, so triangles stay counter-clockwise seen from outside.
// Triangles with a repeated vertex index (zero area by construction) are dropped.
//
// Per-triangle NIR albedo: the primitive's material `extras.nir_albedo` (a number in [0, 1]) if
// present, else `default_albedo` (in [0, 1]).
//
// Files: every buffer and image URI that is not a data: URI is resolved relative to the glTF
// file's directory and, after canonicalisation ("..", symlinks), must lie inside that directory's
// tree or inside `allowed_root` (the scene's directory); absolute URIs and URIs with a scheme are
// rejected. Only the buffer files so approved are ever read; images are neither read nor decoded.
//
// Throws InputError (one line, naming `file`, with the glTF JSON path as key where there is one)
// for an unreadable file, malformed JSON or GLB, a URI outside allowed_root, a missing buffer file,
// an out-of-range index or accessor, an unsupported feature (sparse or quantised POSITION, a
// required geometry extension), no triangles at all, or non-finite positions.
TriangleMesh LoadGltf(const std::filesystem::path& file, const std::filesystem::path& allowed_root,
                      float default_albedo);

// The camera-convention object frame (+x right, +y down, +z forward, as the builtin assets) from
// the glTF 2.0 frame (+Y up, +Z the asset's front, right-handed): a half turn about x,
// (X, Y, Z) -> (X, -Y, -Z). A glTF model so turned, placed in front of a camera with identity pose,
// stands upright and faces the camera, with its +X side on the right of the image.
inline Eigen::Matrix3d ObjectFromGltf() {
  return Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix();
}

}  // namespace aquatof
