// Tests of LoadGltf and of glTF assets in scenes. Every glTF file is generated here, at test time,
// in a fresh temporary directory; the oracles are closed-form transforms of a unit square, the
// glTF 2.0 spec's axes (+Y up, +Z the asset's front) and the albedos written into the file.
#include "aquatof/sim/gltf_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/sim/scene_meshes.h"
#include "common/test_util.h"
#include "sim_test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using testing::TempDir;
using testing::WriteText;

constexpr float kDefaultAlbedo = 0.7f;

template <typename T>
void Append(std::string* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  bytes->append(raw, sizeof(T));
}

std::string Base64(const std::string& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t group = static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16;
    if (i + 1 < bytes.size()) group |= static_cast<unsigned char>(bytes[i + 1]) * 256u;
    if (i + 2 < bytes.size()) group |= static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(group >> 18) & 63u];
    out += kAlphabet[(group >> 12) & 63u];
    out += i + 1 < bytes.size() ? kAlphabet[(group >> 6) & 63u] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[group & 63u] : '=';
  }
  return out;
}

std::string DataUri(const std::string& bytes) {
  return "data:application/octet-stream;base64," + Base64(bytes);
}

// The unit square in z = 0, counter-clockwise seen from +z, as two triangles.
const std::vector<Eigen::Vector3d> kSquare = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
const std::vector<Eigen::Vector3i> kSquareTriangles = {{0, 1, 2}, {0, 2, 3}};

// 48 bytes of float positions, then 12 bytes of u16 indices.
std::string SquareBytes() {
  std::string bytes;
  for (const Eigen::Vector3d& p : kSquare) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<float>(p[k]));
  }
  for (const Eigen::Vector3i& t : kSquareTriangles) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<std::uint16_t>(t[k]));
  }
  return bytes;
}

// One mesh (the square), one node instancing it, one scene; `buffer` is buffers[0].
Json SquareDocument(const Json& buffer) {
  Json doc;
  doc["asset"] = {{"version", "2.0"}};
  doc["scene"] = 0;
  doc["scenes"] = Json::array({{{"nodes", {0}}}});
  doc["nodes"] = Json::array({{{"mesh", 0}}});
  doc["meshes"] = Json::array(
      {{{"primitives", Json::array({{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}})}}});
  doc["accessors"] =
      Json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                   {{"bufferView", 1}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}});
  doc["bufferViews"] = Json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
                                    {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 12}}});
  doc["buffers"] = Json::array({buffer});
  return doc;
}

Json EmbeddedSquareDocument() {
  return SquareDocument({{"byteLength", 60}, {"uri", DataUri(SquareBytes())}});
}

void ExpectVerticesNear(const TriangleMesh& mesh, const std::vector<Eigen::Vector3d>& expected,
                        double tolerance) {
  ASSERT_EQ(mesh.vertices.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LE((mesh.vertices[i] - expected[i]).cwiseAbs().maxCoeff(), tolerance)
        << "vertex " << i << " is " << mesh.vertices[i].transpose() << ", expected "
        << expected[i].transpose();
  }
}

Eigen::Vector3d TriangleNormal(const TriangleMesh& mesh, std::size_t t) {
  const Eigen::Vector3i& tri = mesh.triangles[t];
  const Eigen::Vector3d& a = mesh.vertices[static_cast<std::size_t>(tri[0])];
  const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(tri[1])];
  const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(tri[2])];
  return (b - a).cross(c - a).normalized();
}

struct Failure {
  std::string what;
  std::string key;
};

// The InputError LoadGltf throws; a test failure if it throws nothing.
Failure LoadFailure(const fs::path& file, const fs::path& root) {
  try {
    LoadGltf(file, root, kDefaultAlbedo);
  } catch (const InputError& e) {
    return {e.what(), e.key()};
  }
  ADD_FAILURE() << "LoadGltf(" << file << ") did not throw InputError";
  return {};
}

void ExpectOneLineNaming(const Failure& failure, const fs::path& file) {
  EXPECT_NE(failure.what.find(file.string()), std::string::npos) << failure.what;
  EXPECT_EQ(failure.what.find('\n'), std::string::npos) << failure.what;
  EXPECT_EQ(failure.what.find('\r'), std::string::npos) << failure.what;
}

// Oracle: rotating (x, y, 0) by +90 degrees about z gives (-y, x, 0); then add (0, 0, 0.5).
std::vector<Eigen::Vector3d> RotatedTranslatedSquare() {
  std::vector<Eigen::Vector3d> expected;
  for (const Eigen::Vector3d& p : kSquare) expected.emplace_back(-p.y(), p.x(), 0.5);
  return expected;
}

Json RotatedTranslatedNode() {
  const double half = std::sqrt(0.5);  // sin(45 deg) = cos(45 deg); glTF order (x, y, z, w)
  return {{"mesh", 0}, {"translation", {0.0, 0.0, 0.5}}, {"rotation", {0.0, 0.0, half, half}}};
}

// (1) Oracle: closed-form rotation and translation of the square's corners.
TEST(GltfLoader, EmbeddedBufferWithTranslationAndRotation) {
  TempDir dir;
  Json doc = EmbeddedSquareDocument();
  doc["nodes"][0] = RotatedTranslatedNode();
  const fs::path file = dir.path() / "square.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  ExpectVerticesNear(mesh, RotatedTranslatedSquare(), 1e-12);
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.triangles[0], kSquareTriangles[0]);
  EXPECT_EQ(mesh.triangles[1], kSquareTriangles[1]);
  EXPECT_EQ(mesh.nir_albedo, std::vector<float>(2, kDefaultAlbedo));
}

// (2) Oracle: p_scene = T_parent * S_parent * M_child * p, composed by hand; the child's matrix is
// a +90 degree rotation about x, (x, y, z) -> (x, -z, y), plus a translation (0, 0, 1).
TEST(GltfLoader, TwoLevelHierarchyComposesScaleAndMatrix) {
  TempDir dir;
  Json doc = EmbeddedSquareDocument();
  // Column-major, as glTF stores it.
  const Json child_matrix = {1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 1, 1};
  doc["nodes"] = Json::array({{{"children", {1}}, {"translation", {1, 0, 0}}, {"scale", {2, 3, 4}}},
                              {{"mesh", 0}, {"matrix", child_matrix}}});
  const fs::path file = dir.path() / "hierarchy.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  std::vector<Eigen::Vector3d> expected;
  for (const Eigen::Vector3d& p : kSquare) {
    const Eigen::Vector3d in_parent(p.x(), -p.z(), p.y() + 1.0);
    expected.emplace_back(2.0 * in_parent.x() + 1.0, 3.0 * in_parent.y(), 4.0 * in_parent.z());
  }
  ExpectVerticesNear(mesh, expected, 1e-12);
  // Positive determinant: winding kept. The square's +z normal maps to -y by the rotation about x.
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_LT((TriangleNormal(mesh, 0) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
}

// Oracle: a mirror (scale -1 in x) maps the square's outward normal +z to +z (normals transform by
// the inverse transpose); without the winding flip the vertex-order normal would be -z.
TEST(GltfLoader, MirroringNodeFlipsWinding) {
  TempDir dir;
  Json doc = EmbeddedSquareDocument();
  doc["nodes"][0]["scale"] = {-1, 1, 1};
  const fs::path file = dir.path() / "mirror.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  ASSERT_EQ(mesh.triangles.size(), 2u);
  for (std::size_t t = 0; t < 2; ++t) {
    EXPECT_LT((TriangleNormal(mesh, t) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12) << t;
  }
}

// Oracle: without scenes every root node is instanced (node 0 with child 1, and node 2), each by
// a pure translation; with "scene": 1 only scene 1's node is.
TEST(GltfLoader, SceneSelection) {
  TempDir dir;
  Json doc = EmbeddedSquareDocument();
  doc.erase("scene");
  doc.erase("scenes");
  doc["nodes"] = Json::array({{{"mesh", 0}, {"children", {1}}, {"translation", {0, 0, 1}}},
                              {{"mesh", 0}, {"translation", {0, 0, 2}}},
                              {{"mesh", 0}, {"translation", {0, 0, 5}}}});
  const fs::path no_scenes = dir.path() / "no_scenes.gltf";
  WriteText(no_scenes, doc.dump());
  const TriangleMesh all_roots = LoadGltf(no_scenes, dir.path(), kDefaultAlbedo);
  ASSERT_EQ(all_roots.vertices.size(), 12u);
  std::vector<double> heights;
  for (std::size_t i = 0; i < 12; i += 4) heights.push_back(all_roots.vertices[i].z());
  std::sort(heights.begin(), heights.end());
  EXPECT_EQ(heights, (std::vector<double>{1.0, 3.0, 5.0}));

  doc["scenes"] = Json::array({{{"nodes", {0}}}, {{"nodes", {2}}}});
  doc["scene"] = 1;
  const fs::path second_scene = dir.path() / "second_scene.gltf";
  WriteText(second_scene, doc.dump());
  const TriangleMesh scene_one = LoadGltf(second_scene, dir.path(), kDefaultAlbedo);
  ASSERT_EQ(scene_one.vertices.size(), 4u);
  EXPECT_EQ(scene_one.vertices[0], Eigen::Vector3d(0, 0, 5));
}

// (3) Oracle: the untransformed square, read from .bin files next to (and below) the .gltf; the
// second URI is percent-encoded ("%20" is a space).
TEST(GltfLoader, ExternalBinBuffer) {
  TempDir dir;
  WriteText(dir.path() / "square.bin", SquareBytes());
  WriteText(dir.path() / "sub dir" / "square.bin", SquareBytes());
  const fs::path file = dir.path() / "external.gltf";
  WriteText(file, SquareDocument({{"byteLength", 60}, {"uri", "square.bin"}}).dump());
  ExpectVerticesNear(LoadGltf(file, dir.path(), kDefaultAlbedo), kSquare, 0.0);

  const fs::path encoded = dir.path() / "encoded.gltf";
  WriteText(encoded, SquareDocument({{"byteLength", 60}, {"uri", "sub%20dir/square.bin"}}).dump());
  ExpectVerticesNear(LoadGltf(encoded, dir.path(), kDefaultAlbedo), kSquare, 0.0);
}

// (4) Oracle: the policy. The escaping files exist and are valid, so only the policy can reject.
TEST(GltfLoader, UrisOutsideAllowedRootAreRejected) {
  TempDir dir;
  const fs::path root = dir.path() / "scene";
  const fs::path outside = dir.path() / "outside.bin";
  WriteText(outside, SquareBytes());
  WriteText(root / "square.bin", SquareBytes());
  fs::create_symlink(outside, root / "link.bin");

  const std::vector<std::string> uris = {
      "../outside.bin",        outside.string(),     (root / "square.bin").string(), "link.bin",
      "sub/../../outside.bin", "%2E%2E/outside.bin", "file:///" + outside.string()};
  for (std::size_t i = 0; i < uris.size(); ++i) {
    const fs::path file = root / ("escape" + std::to_string(i) + ".gltf");
    WriteText(file, SquareDocument({{"byteLength", 60}, {"uri", uris[i]}}).dump());
    const Failure failure = LoadFailure(file, root);
    ExpectOneLineNaming(failure, file);
    EXPECT_EQ(failure.key, "buffers[0].uri") << uris[i];
  }

  // Images are held to the same policy although they are never read.
  Json doc = EmbeddedSquareDocument();
  doc["images"] = Json::array({{{"uri", "../outside.png"}}});
  const fs::path image_file = root / "image.gltf";
  WriteText(image_file, doc.dump());
  const Failure failure = LoadFailure(image_file, root);
  ExpectOneLineNaming(failure, image_file);
  EXPECT_EQ(failure.key, "images[0].uri");
}

// Oracle: an image inside the root that is not a decodable image does not matter: images are
// neither read nor decoded.
TEST(GltfLoader, ImagesAreIgnored) {
  TempDir dir;
  WriteText(dir.path() / "texture.png", "not a png");
  Json doc = EmbeddedSquareDocument();
  doc["images"] = Json::array({{{"uri", "texture.png"}}, {{"uri", "missing.png"}}});
  const fs::path file = dir.path() / "textured.gltf";
  WriteText(file, doc.dump());
  ExpectVerticesNear(LoadGltf(file, dir.path(), kDefaultAlbedo), kSquare, 0.0);
}

// (5) Oracle: each input is broken by construction.
TEST(GltfLoader, BrokenInputsGiveOneLineInputErrors) {
  TempDir dir;
  const fs::path malformed = dir.path() / "malformed.gltf";
  WriteText(malformed, "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [\n}\n");
  ExpectOneLineNaming(LoadFailure(malformed, dir.path()), malformed);

  // A number beyond double's range: nlohmann-json throws out_of_range, not parse_error.
  const fs::path overflow = dir.path() / "overflow.gltf";
  WriteText(overflow, "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 1e999}");
  ExpectOneLineNaming(LoadFailure(overflow, dir.path()), overflow);

  const fs::path missing = dir.path() / "does_not_exist.gltf";
  ExpectOneLineNaming(LoadFailure(missing, dir.path()), missing);

  const fs::path missing_bin = dir.path() / "missing_bin.gltf";
  WriteText(missing_bin, SquareDocument({{"byteLength", 60}, {"uri", "missing.bin"}}).dump());
  const Failure failure = LoadFailure(missing_bin, dir.path());
  ExpectOneLineNaming(failure, missing_bin);
  EXPECT_EQ(failure.key, "buffers[0].uri");

  // Valid JSON that tinygltf itself rejects with two lines ("'uri' is missing ..." and "File not
  // found ..."): they must come out as one.
  Json doc = EmbeddedSquareDocument();
  doc["buffers"][0].erase("uri");
  const fs::path rejected = dir.path() / "rejected.gltf";
  WriteText(rejected, doc.dump());
  const Failure tinygltf_failure = LoadFailure(rejected, dir.path());
  ExpectOneLineNaming(tinygltf_failure, rejected);
  EXPECT_NE(tinygltf_failure.what.find("; "), std::string::npos) << tinygltf_failure.what;

  // A .bin shorter than the accessors need.
  WriteText(dir.path() / "short.bin", SquareBytes().substr(0, 40));
  Json short_doc = SquareDocument({{"byteLength", 40}, {"uri", "short.bin"}});
  short_doc["bufferViews"][0]["byteLength"] = 40;
  short_doc["bufferViews"][1]["byteOffset"] = 28;
  const fs::path short_file = dir.path() / "short.gltf";
  WriteText(short_file, short_doc.dump());
  const Failure out_of_range = LoadFailure(short_file, dir.path());
  ExpectOneLineNaming(out_of_range, short_file);
  EXPECT_EQ(out_of_range.key, "accessors[0]");
}

// Oracle: each geometry is invalid by construction.
TEST(GltfLoader, InvalidGeometryIsRejected) {
  TempDir dir;
  const auto expect_rejected = [&](const std::string& name, const Json& doc,
                                   const std::string& key) {
    const fs::path file = dir.path() / (name + ".gltf");
    WriteText(file, doc.dump());
    const Failure failure = LoadFailure(file, dir.path());
    ExpectOneLineNaming(failure, file);
    EXPECT_EQ(failure.key, key) << name << ": " << failure.what;
  };
  std::string nan_bytes = SquareBytes();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan_bytes.data() + 16, &nan, sizeof(float));
  expect_rejected("nan", SquareDocument({{"byteLength", 60}, {"uri", DataUri(nan_bytes)}}),
                  "accessors[0]");

  std::string bad_index = SquareBytes();
  const std::uint16_t four = 4;
  std::memcpy(bad_index.data() + 50, &four, sizeof(four));
  expect_rejected("index", SquareDocument({{"byteLength", 60}, {"uri", DataUri(bad_index)}}),
                  "accessors[1]");

  Json points = EmbeddedSquareDocument();
  points["meshes"][0]["primitives"][0]["mode"] = 0;
  expect_rejected("points", points, "");

  Json cycle = EmbeddedSquareDocument();
  cycle["nodes"] = Json::array({{{"mesh", 0}, {"children", {1}}}, {{"children", {0}}}});
  expect_rejected("cycle", cycle, "nodes[0]");

  Json draco = EmbeddedSquareDocument();
  draco["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  expect_rejected("draco", draco, "extensionsRequired");
}

// (6) Oracle: the albedo written into the material, and the default where there is none.
TEST(GltfLoader, MaterialExtrasSetAlbedo) {
  TempDir dir;
  Json doc = EmbeddedSquareDocument();
  const Json primitive = doc["meshes"][0]["primitives"][0];
  Json with_albedo = primitive;
  with_albedo["material"] = 0;
  Json without_albedo = primitive;
  without_albedo["material"] = 1;
  doc["meshes"][0]["primitives"] = Json::array({with_albedo, without_albedo, primitive});
  doc["materials"] = Json::array({{{"extras", {{"nir_albedo", 0.2}}}}, {{"name", "plain"}}});
  const fs::path file = dir.path() / "albedo.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  EXPECT_EQ(mesh.nir_albedo, (std::vector<float>{0.2f, 0.2f, kDefaultAlbedo, kDefaultAlbedo,
                                                 kDefaultAlbedo, kDefaultAlbedo}));

  doc["materials"][0]["extras"]["nir_albedo"] = 1.5;
  const fs::path bad = dir.path() / "bad_albedo.gltf";
  WriteText(bad, doc.dump());
  const Failure failure = LoadFailure(bad, dir.path());
  ExpectOneLineNaming(failure, bad);
  EXPECT_EQ(failure.key, "materials[0].extras.nir_albedo");
}

// (7) Oracle: the square's own indices, read back through u8, u16 and u32 index accessors, from
// positions interleaved with NaN padding (a misread stride or offset gives NaN, which is an
// error, or a wrong vertex).
TEST(GltfLoader, IndexTypesAndStridedPositions) {
  TempDir dir;
  std::string bytes(8, '\0');  // the bufferView starts at byte 8
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const Eigen::Vector3d& p : kSquare) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<float>(p[k]));
    for (int k = 0; k < 4; ++k) Append(&bytes, nan);  // 28-byte stride
  }
  const std::size_t positions_length = bytes.size() - 8;
  const std::size_t u32_offset = bytes.size();
  for (const Eigen::Vector3i& t : kSquareTriangles) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<std::uint32_t>(t[k]));
  }
  const std::size_t u16_offset = bytes.size();
  for (const Eigen::Vector3i& t : kSquareTriangles) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<std::uint16_t>(t[k]));
  }
  const std::size_t u8_offset = bytes.size();
  for (const Eigen::Vector3i& t : kSquareTriangles) {
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<std::uint8_t>(t[k]));
  }

  Json doc;
  doc["asset"] = {{"version", "2.0"}};
  doc["nodes"] = Json::array({{{"mesh", 0}}});
  Json primitives = Json::array();
  for (int indices = 1; indices <= 3; ++indices) {
    primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", indices}});
  }
  primitives.push_back({{"attributes", {{"POSITION", 4}}}});  // non-indexed
  doc["meshes"] = Json::array({{{"primitives", primitives}}});
  doc["bufferViews"] = Json::array(
      {{{"buffer", 0}, {"byteOffset", 8}, {"byteLength", positions_length}, {"byteStride", 28}},
       {{"buffer", 0}, {"byteOffset", u32_offset}, {"byteLength", 24}},
       {{"buffer", 0}, {"byteOffset", u16_offset}, {"byteLength", 12}},
       {{"buffer", 0}, {"byteOffset", u8_offset}, {"byteLength", 6}}});
  doc["accessors"] =
      Json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                   {{"bufferView", 1}, {"componentType", 5125}, {"count", 6}, {"type", "SCALAR"}},
                   {{"bufferView", 2}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}},
                   {{"bufferView", 3}, {"componentType", 5121}, {"count", 6}, {"type", "SCALAR"}},
                   // Vertices 1, 2, 3 through a byteOffset of one stride: one non-indexed triangle.
                   {{"bufferView", 0},
                    {"byteOffset", 28},
                    {"componentType", 5126},
                    {"count", 3},
                    {"type", "VEC3"}}});
  doc["buffers"] = Json::array({{{"byteLength", bytes.size()}, {"uri", DataUri(bytes)}}});
  const fs::path file = dir.path() / "strided.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  std::vector<Eigen::Vector3d> expected;
  for (int copy = 0; copy < 3; ++copy)
    expected.insert(expected.end(), kSquare.begin(), kSquare.end());
  expected.insert(expected.end(), kSquare.begin() + 1, kSquare.end());
  ExpectVerticesNear(mesh, expected, 0.0);
  ASSERT_EQ(mesh.triangles.size(), 7u);
  for (int copy = 0; copy < 3; ++copy) {
    const Eigen::Vector3i offset = Eigen::Vector3i::Constant(4 * copy);
    EXPECT_EQ(mesh.triangles[static_cast<std::size_t>(2 * copy)], kSquareTriangles[0] + offset);
    EXPECT_EQ(mesh.triangles[static_cast<std::size_t>(2 * copy + 1)], kSquareTriangles[1] + offset);
  }
  EXPECT_EQ(mesh.triangles[6], Eigen::Vector3i(12, 13, 14));

  // One element too many for the strided bufferView.
  doc["accessors"][0]["count"] = 5;
  const fs::path too_long = dir.path() / "too_long.gltf";
  WriteText(too_long, doc.dump());
  const Failure failure = LoadFailure(too_long, dir.path());
  ExpectOneLineNaming(failure, too_long);
  EXPECT_EQ(failure.key, "accessors[0]");
}

// Oracle: the glTF topology definitions; a strip 0 1 3 2 and a fan 0 1 2 3 over the square both
// give two triangles whose vertex-order normal is the square's +z.
TEST(GltfLoader, StripsAndFansAreTriangulated) {
  TempDir dir;
  std::string bytes = SquareBytes().substr(0, 48);
  for (const int i : {0, 1, 3, 2}) Append(&bytes, static_cast<std::uint16_t>(i));  // strip
  for (const int i : {0, 1, 2, 3}) Append(&bytes, static_cast<std::uint16_t>(i));  // fan
  Json doc = SquareDocument({{"byteLength", bytes.size()}, {"uri", DataUri(bytes)}});
  doc["bufferViews"][1]["byteLength"] = 16;
  doc["accessors"][1]["count"] = 4;
  doc["accessors"].push_back({{"bufferView", 1},
                              {"byteOffset", 8},
                              {"componentType", 5123},
                              {"count", 4},
                              {"type", "SCALAR"}});
  doc["meshes"][0]["primitives"] =
      Json::array({{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 5}},
                   {{"attributes", {{"POSITION", 0}}}, {"indices", 2}, {"mode", 6}}});
  const fs::path file = dir.path() / "strip_fan.gltf";
  WriteText(file, doc.dump());

  const TriangleMesh mesh = LoadGltf(file, dir.path(), kDefaultAlbedo);
  ASSERT_EQ(mesh.triangles.size(), 4u);
  EXPECT_EQ(mesh.triangles[0], Eigen::Vector3i(0, 1, 3));
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(1, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(5, 6, 4));
  EXPECT_EQ(mesh.triangles[3], Eigen::Vector3i(6, 7, 4));
  for (std::size_t t = 0; t < 4; ++t) {
    EXPECT_LT((TriangleNormal(mesh, t) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12) << t;
  }
}

// A GLB container assembled by hand: 12-byte header, JSON chunk padded with spaces, BIN chunk
// padded with zeros (glTF 2.0 spec, "Binary glTF Layout").
std::string Glb(const Json& doc, const std::string& bin) {
  std::string json = doc.dump();
  while (json.size() % 4 != 0) json += ' ';
  std::string padded_bin = bin;
  while (padded_bin.size() % 4 != 0) padded_bin += '\0';
  const std::size_t bin_chunk_size = padded_bin.empty() ? 0 : 8 + padded_bin.size();
  std::string glb = "glTF";
  Append(&glb, std::uint32_t{2});
  Append(&glb, static_cast<std::uint32_t>(12 + 8 + json.size() + bin_chunk_size));
  Append(&glb, static_cast<std::uint32_t>(json.size()));
  Append(&glb, std::uint32_t{0x4E4F534A});  // "JSON"
  glb += json;
  if (padded_bin.empty()) return glb;  // the spec says to omit an empty BIN chunk
  Append(&glb, static_cast<std::uint32_t>(padded_bin.size()));
  Append(&glb, std::uint32_t{0x004E4942});  // "BIN\0"
  glb += padded_bin;
  return glb;
}

// (8) Oracle: as test (1), from a binary container.
TEST(GltfLoader, GlbWithEmbeddedBinChunk) {
  TempDir dir;
  const fs::path root = dir.path() / "scene";
  Json doc = SquareDocument({{"byteLength", 60}});
  doc["nodes"][0] = RotatedTranslatedNode();
  const fs::path file = root / "square.glb";
  WriteText(file, Glb(doc, SquareBytes()));

  const TriangleMesh mesh = LoadGltf(file, root, kDefaultAlbedo);
  ExpectVerticesNear(mesh, RotatedTranslatedSquare(), 1e-12);
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.triangles[1], kSquareTriangles[1]);

  // The URI policy holds for GLB files too.
  Json escaping = SquareDocument({{"byteLength", 60}, {"uri", "../outside.bin"}});
  WriteText(dir.path() / "outside.bin", SquareBytes());
  const fs::path escaping_file = root / "escaping.glb";
  WriteText(escaping_file, Glb(escaping, ""));
  const Failure failure = LoadFailure(escaping_file, root);
  ExpectOneLineNaming(failure, escaping_file);
  EXPECT_EQ(failure.key, "buffers[0].uri");
}

// Oracle: the policy for a shared asset folder. The scene is in root/scenes/, the asset in
// root/assets/boat/ with its buffers beside it and below it; every file exists and is valid, so
// only the policy decides. Buffers may lie in the glTF file's own directory tree or in the
// scene's; a ".." out of both, an absolute path and a symlink leading out are refused.
TEST(GltfLoader, BuffersBesideTheGltfInASharedAssetFolder) {
  TempDir dir;
  const fs::path scenes = dir.path() / "scenes";
  const fs::path boat = dir.path() / "assets" / "boat";
  fs::create_directories(scenes);
  WriteText(boat / "boat.bin", SquareBytes());
  WriteText(boat / "parts" / "hull.bin", SquareBytes());
  WriteText(dir.path() / "assets" / "other" / "other.bin", SquareBytes());
  WriteText(scenes / "in_scene.bin", SquareBytes());
  fs::create_symlink(dir.path() / "assets" / "other" / "other.bin", boat / "link.bin");

  const std::vector<std::string> allowed = {"boat.bin", "parts/hull.bin", "parts/../boat.bin",
                                            "../../scenes/in_scene.bin"};
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    const fs::path file = boat / ("allowed" + std::to_string(i) + ".gltf");
    WriteText(file, SquareDocument({{"byteLength", 60}, {"uri", allowed[i]}}).dump());
    ExpectVerticesNear(LoadGltf(file, scenes, kDefaultAlbedo), kSquare, 0.0);
  }
  const std::vector<std::string> refused = {"../other/other.bin", "parts/../../other/other.bin",
                                            "link.bin", (boat / "boat.bin").string(),
                                            "%2E%2E/other/other.bin"};
  for (std::size_t i = 0; i < refused.size(); ++i) {
    const fs::path file = boat / ("refused" + std::to_string(i) + ".gltf");
    WriteText(file, SquareDocument({{"byteLength", 60}, {"uri", refused[i]}}).dump());
    const Failure failure = LoadFailure(file, scenes);
    ExpectOneLineNaming(failure, file);
    EXPECT_EQ(failure.key, "buffers[0].uri") << refused[i];
    EXPECT_NE(failure.what.find(boat.string()), std::string::npos) << failure.what;
  }
}

// Oracle: the glTF 2.0 spec's axes (+Y up, +Z the asset's front, right-handed) against the camera
// convention (+y down, +z forward): up goes to -y, the front to -z (toward a camera looking along
// +z), and a proper rotation keeps +X = (+Y) x (+Z) consistent: +X goes to (-y) x (-z) = +x.
TEST(GltfFrame, ObjectFromGltfIsAHalfTurnAboutX) {
  const Eigen::Matrix3d r = ObjectFromGltf();
  EXPECT_EQ(r * Eigen::Vector3d::UnitY(), Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(r * Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(r * Eigen::Vector3d::UnitX(), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(r.determinant(), 1.0);
}

// A plate written as a glTF exporter with +Y up writes it: 0.4 x 0.4 m in the plane Z = 0, facing
// +Z (the front). Its top half (Y > 0) is marked: albedo 0.9 on the +X side, 0.5 on the -X side;
// its bottom half has albedo 0.1.
std::string MarkedPlateGltf() {
  struct Quad {
    double x0, x1, y0, y1;
    double albedo;
  };
  const std::vector<Quad> quads = {
      {0.0, 0.2, 0.0, 0.2, 0.9}, {-0.2, 0.0, 0.0, 0.2, 0.5}, {-0.2, 0.2, -0.2, 0.0, 0.1}};
  std::string bytes;
  for (const Quad& q : quads) {
    for (const auto& [x, y] : std::vector<std::pair<double, double>>{
             {q.x0, q.y0}, {q.x1, q.y0}, {q.x1, q.y1}, {q.x0, q.y1}}) {
      Append(&bytes, static_cast<float>(x));
      Append(&bytes, static_cast<float>(y));
      Append(&bytes, 0.0f);
    }
  }
  const std::size_t index_offset = bytes.size();
  for (const Eigen::Vector3i& t : kSquareTriangles) {  // counter-clockwise seen from +Z
    for (int k = 0; k < 3; ++k) Append(&bytes, static_cast<std::uint16_t>(t[k]));
  }
  Json doc;
  doc["asset"] = {{"version", "2.0"}};
  doc["scene"] = 0;
  doc["scenes"] = Json::array({{{"nodes", {0}}}});
  doc["nodes"] = Json::array({{{"mesh", 0}}});
  Json primitives = Json::array(), accessors = Json::array(), views = Json::array(),
       materials = Json::array();
  for (std::size_t i = 0; i < quads.size(); ++i) {
    views.push_back({{"buffer", 0}, {"byteOffset", 48 * i}, {"byteLength", 48}});
    accessors.push_back(
        {{"bufferView", i}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}});
    materials.push_back({{"extras", {{"nir_albedo", quads[i].albedo}}}});
    primitives.push_back(
        {{"attributes", {{"POSITION", i}}}, {"indices", quads.size()}, {"material", i}});
  }
  views.push_back({{"buffer", 0}, {"byteOffset", index_offset}, {"byteLength", 12}});
  accessors.push_back(
      {{"bufferView", quads.size()}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}});
  doc["meshes"] = Json::array({{{"primitives", primitives}}});
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["materials"] = materials;
  doc["buffers"] = Json::array({{{"byteLength", bytes.size()}, {"uri", DataUri(bytes)}}});
  return doc.dump();
}

// The amplitude of the --ideal render of the marked plate 1 m in front of a bare camera in air,
// at four pixels 30 px from the principal point: {top-left, top-right, bottom-left, bottom-right}
// of the image (top = small v = -y).
std::vector<double> MarkedPlateCorners(const std::string& frame_key) {
  TempDir dir;
  WriteText(dir.path() / "plate.gltf", MarkedPlateGltf());
  const Scene scene = ParseScene(
      "format: aquatof-scene/1\n"
      "medium: {kind: air}\n"
      "objects:\n"
      "  - asset: plate.gltf\n" +
          frame_key + "    pose: {translation_m: [0, 0, 1]}\n",
      (dir.path() / "scene.yaml").string(), dir.path(), {});
  const Intrinsics& k = scene.sensor.intrinsics;
  const int cu = static_cast<int>(std::lround(k.cx_px)),
            cv = static_cast<int>(std::lround(k.cy_px));
  const Renderer renderer(scene, LoadSceneMeshes(scene),
                          testing::Roi(cu - 31, cv - 31, 63, 63, /*ideal=*/true));
  const RenderedFrame f = renderer.Render(0, Rigid3{});
  std::vector<double> out;
  for (const auto& [du, dv] :
       std::vector<std::pair<int, int>>{{-30, -30}, {30, -30}, {-30, 30}, {30, 30}})
    out.push_back(f.amplitude_dn[f.index(cu + du, cv + dv)]);
  return out;
}

// Oracle: the glTF spec's +Y is up, so the marked top half comes out in the top of the image, its
// +X side on the right; amplitudes scale with the albedos written into the file (Lambert, the same
// geometry at the four pixels to within their 0.4 px asymmetry about the principal point).
TEST(GltfFrame, ATopMarkedModelComesOutUp) {
  for (const std::string& key : {std::string(), std::string("    frame: gltf\n")}) {
    const std::vector<double> a = MarkedPlateCorners(key);  // TL, TR, BL, BR
    ASSERT_GT(a[3], 0.0) << key;
    EXPECT_NEAR(a[1] / a[3], 0.9 / 0.1, 0.05 * 9.0) << key;
    EXPECT_NEAR(a[0] / a[2], 0.5 / 0.1, 0.05 * 5.0) << key;
    EXPECT_NEAR(a[1] / a[0], 0.9 / 0.5, 0.05 * 1.8) << key;
  }
}

// Oracle: with frame: camera the file's coordinates are used as they are, so +Y is down: the
// marked half is at the bottom of the image, still with its +X side on the right.
TEST(GltfFrame, CameraFrameUsesTheFileAsItIs) {
  const std::vector<double> a = MarkedPlateCorners("    frame: camera\n");  // TL, TR, BL, BR
  ASSERT_GT(a[1], 0.0);
  EXPECT_NEAR(a[3] / a[1], 0.9 / 0.1, 0.05 * 9.0);
  EXPECT_NEAR(a[2] / a[0], 0.5 / 0.1, 0.05 * 5.0);
  EXPECT_NEAR(a[3] / a[2], 0.9 / 0.5, 0.05 * 1.8);
}

// Oracle: ObjectFromGltf, then the pose; vertex for vertex, exactly (the half turn only negates).
TEST(GltfFrame, SceneMeshesTurnGltfIntoTheCameraConvention) {
  TempDir dir;
  WriteText(dir.path() / "square.gltf", EmbeddedSquareDocument().dump());
  const auto load = [&](const std::string& frame_key) {
    const Scene scene = ParseScene(
        "format: aquatof-scene/1\n"
        "objects:\n"
        "  - asset: square.gltf\n" +
            frame_key + "    pose: {translation_m: [0.1, 0.2, 0.5]}\n",
        (dir.path() / "scene.yaml").string(), dir.path(), {});
    return LoadSceneMeshes(scene).at(0);
  };
  std::vector<Eigen::Vector3d> turned, as_is;
  for (const Eigen::Vector3d& p : kSquare) {
    turned.emplace_back(p.x() + 0.1, -p.y() + 0.2, -p.z() + 0.5);
    as_is.emplace_back(p.x() + 0.1, p.y() + 0.2, p.z() + 0.5);
  }
  ExpectVerticesNear(load(""), turned, 0.0);
  ExpectVerticesNear(load("    frame: gltf\n"), turned, 0.0);
  ExpectVerticesNear(load("    frame: camera\n"), as_is, 0.0);
  // A proper rotation keeps the winding: the square's +Z normal becomes -z, toward the camera.
  EXPECT_LT((TriangleNormal(load(""), 0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
}

// Oracle: the scene file of a shared asset folder, scenes/ beside assets/: the buffer beside the
// .gltf is read, and a buffer outside both trees is refused with the object's entry named.
TEST(GltfFrame, SceneWithASharedAssetFolder) {
  TempDir dir;
  const fs::path boat = dir.path() / "assets" / "boat";
  fs::create_directories(dir.path() / "scenes");
  WriteText(boat / "boat.bin", SquareBytes());
  WriteText(boat / "boat.gltf", SquareDocument({{"byteLength", 60}, {"uri", "boat.bin"}}).dump());
  WriteText(dir.path() / "assets" / "other.bin", SquareBytes());
  WriteText(boat / "escape.gltf",
            SquareDocument({{"byteLength", 60}, {"uri", "../other.bin"}}).dump());
  const auto scene_with = [&](const std::string& asset) {
    return ParseScene("format: aquatof-scene/1\nobjects:\n  - asset: " + asset + "\n",
                      (dir.path() / "scenes" / "scene.yaml").string(), dir.path() / "scenes", {});
  };
  EXPECT_EQ(LoadSceneMeshes(scene_with("../assets/boat/boat.gltf")).at(0).vertices.size(), 4u);
  const std::string e =
      testing::ErrorOf([&] { LoadSceneMeshes(scene_with("../assets/boat/escape.gltf")); });
  EXPECT_NE(e.find("objects.0.asset: "), std::string::npos) << e;
  EXPECT_NE(e.find("buffers[0].uri: URI \"../other.bin\""), std::string::npos) << e;
}

}  // namespace
}  // namespace aquatof
