// Tests for core/mesh.h. Oracles: hand-computed geometry (a unit cube has area 6 and bounds
// [0, 1]^3; a 90 degree turn about z maps (x, y, z) to (-y, x, z)); identity of a binary PLY
// write-then-read, bit for bit; and PLY files written here byte by byte from the format
// description (http://paulbourke.net/dataformats/ply/), whose expected content is known.
#include "aquatof/core/mesh.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "aquatof/core/fs.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class MeshTestBase : public ::testing::Test {
 protected:
  // Writes `bytes` to the file `name` in the test's directory; returns its path.
  fs::path Write(const std::string& name, const std::string& bytes) const {
    const fs::path path = root_ / name;
    testing::WriteText(path, bytes);
    return path;
  }

  testing::TempDir temp_dir_;
  const fs::path root_ = temp_dir_.path();
};

class MeshTest : public MeshTestBase {};
class PlyTest : public MeshTestBase {};

// Corner (x, y, z) in {0, 1}^3 is vertex x + 2y + 4z; faces counter-clockwise from outside.
TriangleMesh UnitCube(float albedo = 0.5f) {
  TriangleMesh cube;
  for (int i = 0; i < 8; ++i) cube.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  cube.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                    {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  cube.SetUniformAlbedo(albedo);
  return cube;
}

void ExpectVectorNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, 1e-12) << actual.transpose();
}

// Runs `f`, expecting an InputError whose single-line message names `path` and contains `part`.
template <typename F>
InputError CatchInputError(F&& f, const fs::path& path, const std::string& part) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_NE(message.find(part), std::string::npos) << message;
    return e;
  }
  ADD_FAILURE() << "expected InputError for " << path;
  return InputError("none");
}

// Little-endian binary body builder.
struct Bytes {
  std::string data;
  template <typename T>
  Bytes& Put(T value) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(raw, raw + sizeof(T));
    data.append(reinterpret_cast<const char*>(raw), sizeof(T));
    return *this;
  }
};

// --- Geometry -----------------------------------------------------------------------------

TEST_F(MeshTest, UnitCubeHasAreaSixAndUnitBounds) {
  const TriangleMesh cube = UnitCube();
  EXPECT_DOUBLE_EQ(cube.SurfaceArea(), 6.0);
  const Eigen::AlignedBox3d box = cube.Bounds();
  ExpectVectorNear(box.min(), Eigen::Vector3d(0, 0, 0));
  ExpectVectorNear(box.max(), Eigen::Vector3d(1, 1, 1));
  EXPECT_NO_THROW(cube.Check("cube"));
}

TEST_F(MeshTest, RightTriangleAreaIsHalfTheProductOfTheLegs) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}};
  mesh.triangles = {{0, 1, 2}};
  EXPECT_DOUBLE_EQ(mesh.SurfaceArea(), 6.0);
}

TEST_F(MeshTest, EmptyMeshHasEmptyBoundsAndZeroArea) {
  const TriangleMesh mesh;
  EXPECT_TRUE(mesh.Bounds().isEmpty());
  EXPECT_EQ(mesh.SurfaceArea(), 0.0);
  EXPECT_NO_THROW(mesh.Check("empty"));
}

TEST_F(MeshTest, TransformRotatesAndTranslates) {
  // 90 degrees about z maps (x, y, z) to (-y, x, z); then + (1, 2, 3).
  Rigid3 world_from_cube;
  world_from_cube.rotation = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
  world_from_cube.translation = Eigen::Vector3d(1, 2, 3);
  TriangleMesh cube = UnitCube();
  cube.Transform(world_from_cube);
  ExpectVectorNear(cube.vertices[1], Eigen::Vector3d(1, 3, 3));  // (1, 0, 0)
  ExpectVectorNear(cube.vertices[2], Eigen::Vector3d(0, 2, 3));  // (0, 1, 0)
  ExpectVectorNear(cube.vertices[7], Eigen::Vector3d(0, 3, 4));  // (1, 1, 1)
  ExpectVectorNear(cube.Bounds().min(), Eigen::Vector3d(0, 2, 3));
  ExpectVectorNear(cube.Bounds().max(), Eigen::Vector3d(1, 3, 4));
  EXPECT_NEAR(cube.SurfaceArea(), 6.0, 1e-12);  // rigid motions keep area
}

TEST_F(MeshTest, AppendOffsetsIndicesTransformsAndConcatenatesAlbedo) {
  TriangleMesh scene = UnitCube(0.2f);
  const TriangleMesh other = UnitCube(0.7f);
  Rigid3 scene_from_other;
  scene_from_other.translation = Eigen::Vector3d(2, 0, 0);
  scene.Append(other, scene_from_other);

  ASSERT_EQ(scene.vertices.size(), 16u);
  ASSERT_EQ(scene.num_triangles(), 24u);
  ASSERT_EQ(scene.nir_albedo.size(), 24u);
  EXPECT_EQ(scene.triangles[12], other.triangles[0] + Eigen::Vector3i::Constant(8));
  EXPECT_EQ(scene.triangles[23], other.triangles[11] + Eigen::Vector3i::Constant(8));
  ExpectVectorNear(scene.vertices[9], Eigen::Vector3d(3, 0, 0));  // other's (1, 0, 0)
  EXPECT_EQ(scene.nir_albedo[11], 0.2f);
  EXPECT_EQ(scene.nir_albedo[12], 0.7f);
  EXPECT_NEAR(scene.SurfaceArea(), 12.0, 1e-12);
  ExpectVectorNear(scene.Bounds().min(), Eigen::Vector3d(0, 0, 0));
  ExpectVectorNear(scene.Bounds().max(), Eigen::Vector3d(3, 1, 1));
  EXPECT_NO_THROW(scene.Check("scene"));

  TriangleMesh twice = UnitCube();
  twice.Append(twice);  // appending a mesh to itself duplicates it
  EXPECT_EQ(twice.vertices.size(), 16u);
  EXPECT_NEAR(twice.SurfaceArea(), 12.0, 1e-12);
  EXPECT_NO_THROW(twice.Check("twice"));
}

TEST_F(MeshTest, CheckCatchesBadIndicesAlbedoAndVertices) {
  const auto expect_runtime_error = [](const TriangleMesh& mesh, const std::string& part) {
    try {
      mesh.Check("builtin:cube");
      ADD_FAILURE() << "expected RuntimeError containing " << part;
    } catch (const RuntimeError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("builtin:cube"), std::string::npos) << message;
      EXPECT_NE(message.find(part), std::string::npos) << message;
    }
  };
  TriangleMesh mesh = UnitCube();
  mesh.triangles[5][1] = 8;
  expect_runtime_error(mesh, "triangle 5");
  mesh = UnitCube();
  mesh.triangles[0][0] = -1;
  expect_runtime_error(mesh, "triangle 0");
  mesh = UnitCube();
  mesh.nir_albedo.pop_back();
  expect_runtime_error(mesh, "11 nir_albedo values for 12 triangles");
  mesh = UnitCube();
  mesh.nir_albedo[3] = 1.5f;
  expect_runtime_error(mesh, "outside [0, 1]");
  mesh = UnitCube();
  mesh.nir_albedo[3] = std::numeric_limits<float>::quiet_NaN();
  expect_runtime_error(mesh, "outside [0, 1]");
  mesh = UnitCube();
  mesh.vertices[4].y() = std::numeric_limits<double>::infinity();
  expect_runtime_error(mesh, "vertex 4");
}

// --- PLY ----------------------------------------------------------------------------------

TEST_F(PlyTest, BinaryRoundTripIsBitExact) {
  TriangleMesh mesh = UnitCube();
  mesh.vertices[0] = Eigen::Vector3d(0.1, -1.0 / 3.0, 1e-300);
  mesh.vertices[1] = Eigen::Vector3d(-0.0, std::numeric_limits<double>::denorm_min(), 1e300);
  mesh.vertices[6] = Eigen::Vector3d(std::numbers::pi, -std::numbers::e, 123456.789);
  for (std::size_t t = 0; t < mesh.nir_albedo.size(); ++t) {
    mesh.nir_albedo[t] = static_cast<float>(t) / 11.0f;  // 0 .. 1 inclusive
  }
  const fs::path path = root_ / "meshes" / "truth.ply";
  WritePlyBinary(path, mesh);
  EXPECT_EQ(std::vector<fs::path>(fs::directory_iterator(path.parent_path()), {}),
            std::vector<fs::path>{path});  // no temporary left behind

  // The documented layout.
  const std::string bytes = ReadFile(path);
  const std::string expected_header =
      "ply\nformat binary_little_endian 1.0\ncomment aquatof triangle mesh, metres\n"
      "element vertex 8\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 12\nproperty list uchar int vertex_indices\nproperty float nir_albedo\n"
      "end_header\n";
  ASSERT_EQ(bytes.substr(0, expected_header.size()), expected_header);
  EXPECT_EQ(bytes.size(), expected_header.size() + 8 * 24 + 12 * (1 + 12 + 4));

  const TriangleMesh read = ReadPly(path);
  ASSERT_EQ(read.vertices.size(), mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(read.vertices[v][axis]),
                std::bit_cast<std::uint64_t>(mesh.vertices[v][axis]))
          << "vertex " << v << " axis " << axis;
    }
  }
  EXPECT_EQ(read.triangles, mesh.triangles);
  ASSERT_EQ(read.nir_albedo.size(), mesh.nir_albedo.size());
  for (std::size_t t = 0; t < mesh.nir_albedo.size(); ++t) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(read.nir_albedo[t]),
              std::bit_cast<std::uint32_t>(mesh.nir_albedo[t]));
  }
}

TEST_F(PlyTest, WriteRefusesAnInvalidMesh) {
  TriangleMesh mesh = UnitCube();
  mesh.nir_albedo.pop_back();
  const fs::path path = root_ / "bad.ply";
  try {
    WritePlyBinary(path, mesh);
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(root_));
}

TEST_F(PlyTest, AsciiPolygonsAreFanTriangulated) {
  // A unit square (quad), a triangle and a pentagon; CRLF line ends, comments, obj_info.
  const fs::path path = Write("polygons.ply",
                              "ply\r\n"
                              "format ascii 1.0\r\n"
                              "comment made by hand\r\n"
                              "obj_info test\r\n"
                              "element vertex 6\r\n"
                              "property float x\r\n"
                              "property float y\r\n"
                              "property float z\r\n"
                              "element face 3\r\n"
                              "property list uchar int vertex_indices\r\n"
                              "property float nir_albedo\r\n"
                              "end_header\r\n"
                              "0 0 0\r\n1 0 0\r\n1 1 0\r\n0 1 0\r\n2 0 0\r\n2 1 0.5\r\n"
                              "4 0 1 2 3 0.25\r\n"
                              "3 1 4 2 0.75\r\n"
                              "5 0 1 4 5 3 +1.0\r\n");
  const TriangleMesh mesh = ReadPly(path);
  ASSERT_EQ(mesh.vertices.size(), 6u);
  EXPECT_EQ(mesh.vertices[5], Eigen::Vector3d(2, 1, 0.5));
  const std::vector<Eigen::Vector3i> expected = {{0, 1, 2}, {0, 2, 3}, {1, 4, 2},
                                                 {0, 1, 4}, {0, 4, 5}, {0, 5, 3}};
  EXPECT_EQ(mesh.triangles, expected);
  EXPECT_EQ(mesh.nir_albedo, (std::vector<float>{0.25f, 0.25f, 0.75f, 1.0f, 1.0f, 1.0f}));
  TriangleMesh quad = mesh;
  quad.triangles.resize(2);
  EXPECT_DOUBLE_EQ(quad.SurfaceArea(), 1.0);  // the quad's two triangles cover the square
}

TEST_F(PlyTest, AsciiWithoutAlbedoDefaultsToOneHalf) {
  const fs::path path = Write("plain.ply",
                              "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\n"
                              "property double y\nproperty double z\nelement face 1\n"
                              "property list uchar uint vertex_indices\nend_header\n"
                              "0 0 0\n3 0 0\n0 4 0\n3 0 1 2\n");
  const TriangleMesh mesh = ReadPly(path);
  EXPECT_EQ(mesh.nir_albedo, std::vector<float>{0.5f});
  EXPECT_DOUBLE_EQ(mesh.SurfaceArea(), 6.0);
}

TEST_F(PlyTest, PointCloudWithoutFacesHasNoTriangles) {
  const fs::path path = Write("points.ply",
                              "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                              "property float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n");
  const TriangleMesh mesh = ReadPly(path);
  EXPECT_EQ(mesh.vertices.size(), 2u);
  EXPECT_TRUE(mesh.triangles.empty());
  EXPECT_TRUE(mesh.nir_albedo.empty());
}

TEST_F(PlyTest, BinarySkipsExtraPropertiesAndElementsByTheirSizes) {
  // Vertices with normals, uchar colours and a list; faces with a leading uchar, uint8 counts,
  // uint32 indices, the albedo and a trailing short; then an unrelated element.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 4\n"
      "property float nx\nproperty float x\nproperty float y\nproperty float z\n"
      "property float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
      "property list uchar double texcoord\n"
      "property double confidence\n"
      "element face 2\n"
      "property uchar flags\n"
      "property list uint8 uint32 vertex_indices\n"
      "property float nir_albedo\n"
      "property short material\n"
      "element edge 1\n"
      "property int vertex1\nproperty int vertex2\n"
      "end_header\n";
  const float xyz[4][3] = {{0, 0, 0}, {1.25f, 0, 0}, {1.25f, 2.5f, 0}, {0, 2.5f, -0.125f}};
  Bytes body;
  for (int v = 0; v < 4; ++v) {
    body.Put<float>(9.0f).Put<float>(xyz[v][0]).Put<float>(xyz[v][1]).Put<float>(xyz[v][2]);
    body.Put<float>(-9.0f).Put<float>(7.0f);
    body.Put<std::uint8_t>(255).Put<std::uint8_t>(10).Put<std::uint8_t>(20).Put<std::uint8_t>(30);
    body.Put<std::uint8_t>(static_cast<std::uint8_t>(v));  // a list of v doubles
    for (int k = 0; k < v; ++k) body.Put<double>(100.0 + k);
    body.Put<double>(0.99);
  }
  body.Put<std::uint8_t>(1).Put<std::uint8_t>(3);
  body.Put<std::uint32_t>(0).Put<std::uint32_t>(1).Put<std::uint32_t>(2);
  body.Put<float>(0.125f).Put<std::int16_t>(-7);
  body.Put<std::uint8_t>(0).Put<std::uint8_t>(3);
  body.Put<std::uint32_t>(0).Put<std::uint32_t>(2).Put<std::uint32_t>(3);
  body.Put<float>(0.875f).Put<std::int16_t>(12);
  body.Put<std::int32_t>(0).Put<std::int32_t>(3);
  const fs::path path = Write("extras.ply", header + body.data);

  const TriangleMesh mesh = ReadPly(path);
  ASSERT_EQ(mesh.vertices.size(), 4u);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(mesh.vertices[v], Eigen::Vector3d(xyz[v][0], xyz[v][1], xyz[v][2])) << v;
  }
  EXPECT_EQ(mesh.triangles, (std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(mesh.nir_albedo, (std::vector<float>{0.125f, 0.875f}));
}

TEST_F(PlyTest, BinaryIntCountsAndVertexIndexName) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\n"
      "property double y\nproperty double z\nelement face 1\n"
      "property list int int32 vertex_index\nend_header\n";
  Bytes body;
  for (int v = 0; v < 4; ++v) body.Put<double>(v).Put<double>(v * v).Put<double>(-v);
  body.Put<std::int32_t>(4).Put<std::int32_t>(3).Put<std::int32_t>(2).Put<std::int32_t>(1);
  body.Put<std::int32_t>(0);
  const TriangleMesh mesh = ReadPly(Write("int_counts.ply", header + body.data));
  EXPECT_EQ(mesh.vertices[3], Eigen::Vector3d(3, 9, -3));
  EXPECT_EQ(mesh.triangles, (std::vector<Eigen::Vector3i>{{3, 2, 1}, {3, 1, 0}}));
  EXPECT_EQ(mesh.nir_albedo, (std::vector<float>{0.5f, 0.5f}));
}

TEST_F(PlyTest, TruncatedOrOverlongBinaryThrowsInputError) {
  const fs::path good = root_ / "cube.ply";
  WritePlyBinary(good, UnitCube());
  const std::string bytes = ReadFile(good);
  const std::size_t header_size = bytes.find("end_header\n") + 11;
  for (const std::size_t cut : {bytes.size() - 1, bytes.size() - 7, header_size + 100}) {
    const fs::path path = Write("truncated.ply", bytes.substr(0, cut));
    const InputError e = CatchInputError([&] { ReadPly(path); }, path, "unexpected end of file");
    EXPECT_EQ(e.line(), 0);
  }
  const fs::path overlong = Write("overlong.ply", bytes + "xx");
  CatchInputError([&] { ReadPly(overlong); }, overlong, "2 unexpected bytes");
}

TEST_F(PlyTest, BadHeadersThrowInputErrorWithTheirLine) {
  struct Case {
    std::string text;
    int line;
    std::string part;
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::vector<Case> cases = {
      {"plx\nformat ascii 1.0\n", 0, "not a PLY file"},
      {"", 0, "not a PLY file"},
      {"ply\nformat ascii 2.0\nend_header\n", 2, "format"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\n", 4, "unknown type 'flot'"},
      {"ply\nformat ascii 1.0\nelemnt vertex 1\n", 3, "unknown header keyword 'elemnt'"},
      {"ply\nformat ascii 1.0\nelement vertex -1\n", 3, "element"},
      {"ply\nformat ascii 1.0\nelement vertex 3 4\n", 3, "element"},
      {"ply\nformat ascii 1.0\nproperty float x\n", 3, "before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
       "end_header\n0 0\n",
       3, "has no property z"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\n"
       "property float z\nend_header\n0 0 0\n",
       4, "float or double"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "element face 1\n" +
           "property list float int vertex_indices\nend_header\n",
       8, "integer"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "element face 1\n" +
           "property list ushort int vertex_indices\nend_header\n",
       8, "uchar, int or uint"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "element face 1\n" +
           "property list uchar float vertex_indices\nend_header\n",
       8, "int or uint"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "element face 1\n" +
           "property list uchar int corners\nend_header\n",
       7, "vertex_indices"},
      {"ply\nformat ascii 1.0\nelement vertex 1\n" + xyz, 0, "no end_header"},
      {"ply\nelement vertex 1\n" + xyz + "end_header\n0 0 0\n", 0, "no format line"},
      {"ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\n"
       "end_header\n",
       0, "no vertex element"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    const fs::path path = Write("bad.ply", c.text);
    const InputError e = CatchInputError([&] { ReadPly(path); }, path, c.part);
    EXPECT_EQ(e.line(), c.line);
  }
}

TEST_F(PlyTest, BigEndianIsRejectedWithAClearMessage) {
  const fs::path path = Write("big.ply",
                              "ply\nformat binary_big_endian 1.0\nelement vertex 0\n"
                              "property float x\nproperty float y\nproperty float z\n"
                              "end_header\n");
  const InputError e = CatchInputError([&] { ReadPly(path); }, path, "binary_big_endian");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(std::string(e.what()).find("not supported"), std::string::npos) << e.what();
}

TEST_F(PlyTest, BadBodiesThrowInputError) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
      "property float nir_albedo\nend_header\n";  // 10 header lines
  const std::string vertices = "0 0 0\n1 0 0\n0 1 0\n";
  struct Case {
    std::string body;
    int line;
    std::string part;
  };
  const std::vector<Case> cases = {
      {vertices + "3 0 1 3 0.5\n", 14, "vertex index 3 out of range"},
      {vertices + "3 0 -1 2 0.5\n", 14, "vertex index -1 out of range"},
      {vertices + "2 0 1 0.5\n", 14, "a face with 2 vertices"},
      {vertices + "3 0 1 2 1.5\n", 14, "nir_albedo"},
      {"0 0 0\n1 zero 0\n0 1 0\n3 0 1 2 0.5\n", 12, "'zero' is not a number"},
      {"0 0 0\n1 0 0\n0 1 nan\n3 0 1 2 0.5\n", 13, "not finite"},
      {vertices + "300 0 1 2 0.5\n", 14, "not a valid integer"},
      {vertices + "3 0 1 2\n", 14, "unexpected end of file"},
      {vertices + "3 0 1 2 0.5\n7\n", 15, "unexpected data"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.body);
    const fs::path path = Write("bad_body.ply", header + c.body);
    const InputError e = CatchInputError([&] { ReadPly(path); }, path, c.part);
    EXPECT_EQ(e.line(), c.line);
  }

  // Binary: an index out of range, with no line to report.
  const std::string binary_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  Bytes body;
  body.Put<float>(0).Put<float>(0).Put<float>(0);
  body.Put<std::uint8_t>(3).Put<std::int32_t>(0).Put<std::int32_t>(0).Put<std::int32_t>(5);
  const fs::path path = Write("bad_index.ply", binary_header + body.data);
  const InputError e = CatchInputError([&] { ReadPly(path); }, path, "out of range");
  EXPECT_EQ(e.line(), 0);
  EXPECT_EQ(e.key(), "face");
}

TEST_F(PlyTest, MissingFileThrowsInputError) {
  const fs::path path = root_ / "missing.ply";
  CatchInputError([&] { ReadPly(path); }, path, "");
}

}  // namespace
}  // namespace aquatof
