// Mesh snapshots (sim/snapshot.h): every expected pixel is computed from the documented camera
// model (the pinhole looking at the bounding box, snapshot.h) and the geometry of the scene by a
// ray-plane intersection written out here, independently of Embree.
#include "aquatof/sim/snapshot.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <string>
#include <vector>

#include "aquatof/core/error.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using testing::ErrorOf;

constexpr double kPi = 3.14159265358979323846;

// The square |x|, |y| <= 0.5 in the plane z = 0, red (200, 0, 0) along x = -0.5, blue (0, 0, 200)
// along x = +0.5: the colour is linear in x, which barycentric interpolation reproduces exactly.
TriangleMesh Quad() {
  TriangleMesh mesh;
  mesh.vertices = {{-0.5, -0.5, 0}, {0.5, -0.5, 0}, {0.5, 0.5, 0}, {-0.5, 0.5, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}
const std::vector<SnapshotColour> kQuadColours = {
    {200, 0, 0}, {0, 0, 200}, {0, 0, 200}, {200, 0, 0}};

struct Expected {
  bool hit = false;
  bool near_edge = false;  // within 1.5 pixels of the quad's outline: not compared
  SnapshotColour colour;
};

// The oracle for the quad seen along +z (front) or -z: the bounding box is centred on the origin,
// its corners at +-0.5 in the image's directions and 0 along the view, so the camera is at -D f,
// D = 1.05 max(0.5 / tan(half horizontal fov), 0.5 / tan(half vertical fov)).
// Pixel (u, v) looks along f + (x r + y d) / F; that ray meets z = 0 at (a D r + b D d) with
// a = x / F, b = y / F; the cosine with the normal is 1 / sqrt(1 + a^2 + b^2).
Expected QuadPixel(const SnapshotOptions& o, int u, int v) {
  const bool front = o.view_direction.z() > 0;
  const double focal = 0.5 * o.height / std::tan(0.5 * o.vertical_fov_deg * kPi / 180);
  const double half_v = 0.5 * o.vertical_fov_deg * kPi / 180;
  const double half_h = std::atan(0.5 * o.width / focal);
  const double distance = 1.05 * std::max(0.5 / std::tan(half_h), 0.5 / std::tan(half_v));
  const double a = (u + 0.5 - 0.5 * o.width) / focal;
  const double b = (v + 0.5 - 0.5 * o.height) / focal;
  // Image right is +x seen from the front, -x from behind; image down is +y in both.
  const double x = (front ? 1 : -1) * a * distance;
  const double y = b * distance;
  const double edge_margin = 1.5 * distance / focal;  // 1.5 pixels, in metres on the quad
  Expected e;
  e.hit = std::abs(x) <= 0.5 && std::abs(y) <= 0.5;
  e.near_edge =
      std::abs(std::abs(x) - 0.5) < edge_margin || std::abs(std::abs(y) - 0.5) < edge_margin;
  if (!e.hit) {
    e.colour = o.background;
    return e;
  }
  const double w = x + 0.5;  // 0 at the red side, 1 at the blue side
  const double shade = o.ambient + (1 - o.ambient) / std::sqrt(1 + a * a + b * b);
  e.colour = SnapshotColour(static_cast<unsigned char>(std::lround(200 * (1 - w) * shade)), 0,
                            static_cast<unsigned char>(std::lround(200 * w * shade)));
  return e;
}

void ExpectMatchesOracle(const RgbImage& image, const SnapshotOptions& options) {
  ASSERT_EQ(image.width, options.width);
  ASSERT_EQ(image.height, options.height);
  int compared = 0, hits = 0;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const Expected e = QuadPixel(options, u, v);
      if (e.near_edge) continue;
      ++compared;
      hits += e.hit;
      const SnapshotColour got = image.at(u, v);
      for (int c = 0; c < 3; ++c) {
        // 1 level: float rays and rounding.
        ASSERT_NEAR(got[c], e.colour[c], 1) << "pixel (" << u << ", " << v << ") channel " << c;
      }
    }
  }
  EXPECT_GT(hits, 2000);
  EXPECT_GT(compared - hits, 5000);
}

SnapshotOptions SmallOptions() {
  SnapshotOptions o;
  o.width = 200;
  o.height = 100;
  o.supersampling = 1;
  return o;
}

// Seen from the front: the quad spans [-47.6, +47.6] pixels about the centre (F / D = 95.2 px per
// metre: it fills 1 / 1.05 of the height), red on the left, blue on the right, shaded by the
// headlight; white around it.
TEST(Snapshot, QuadFromTheFrontMatchesTheProjection) {
  const SnapshotOptions o = SmallOptions();
  const RgbImage image = RenderSnapshot(Quad(), kQuadColours, o);
  ExpectMatchesOracle(image, o);
  EXPECT_EQ(image.at(0, 0), SnapshotColour(255, 255, 255));
  EXPECT_EQ(image.at(199, 99), SnapshotColour(255, 255, 255));
  // The centre: half red, half blue, facing the camera (shade ~1).
  const SnapshotColour centre = image.at(100, 50);
  EXPECT_NEAR(centre[0], 99, 2);
  EXPECT_NEAR(centre[2], 101, 2);
}

// From behind (looking along -z): the back face is lit too (|cos|) and the image is mirrored, red
// on the right.
TEST(Snapshot, QuadFromBehindIsMirroredAndLit) {
  SnapshotOptions o = SmallOptions();
  o.view_direction = Eigen::Vector3d(0, 0, -1);
  const RgbImage image = RenderSnapshot(Quad(), kQuadColours, o);
  ExpectMatchesOracle(image, o);
  EXPECT_GT(image.at(130, 50)[0], 150);  // red side on the right
  EXPECT_GT(image.at(70, 50)[2], 150);
}

// Supersampling averages samples: away from the outline it changes nothing beyond rounding.
TEST(Snapshot, SupersamplingKeepsTheInteriorAndSameBytesOnAnyThreadCount) {
  SnapshotOptions o = SmallOptions();
  o.supersampling = 3;
  const RgbImage image = RenderSnapshot(Quad(), kQuadColours, o);
  for (int v = 0; v < o.height; ++v)
    for (int u = 0; u < o.width; ++u) {
      const Expected e = QuadPixel(o, u, v);
      if (e.near_edge) continue;
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(image.at(u, v)[c], e.colour[c], 1) << u << "," << v;
    }
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  EXPECT_EQ(RenderSnapshot(Quad(), kQuadColours, o).pixels, image.pixels);
}

// A point cloud of one point is drawn as a sphere of point_radius_m: the centre pixel looks at it
// head on (shade 1): its colour; the corners are background.
TEST(Snapshot, PointCloudsAreDrawnAsSpheres) {
  SnapshotOptions o = SmallOptions();
  o.point_radius_m = 0.1;
  TriangleMesh cloud;
  cloud.vertices = {{0.2, -0.1, 1.0}};
  const RgbImage image = RenderSnapshot(cloud, {{10, 200, 30}}, o);
  const SnapshotColour centre = image.at(100, 50);
  EXPECT_NEAR(centre[0], 10, 1);
  EXPECT_NEAR(centre[1], 200, 1);
  EXPECT_NEAR(centre[2], 30, 1);
  EXPECT_EQ(image.at(0, 0), SnapshotColour(255, 255, 255));
  EXPECT_EQ(image.at(199, 0), SnapshotColour(255, 255, 255));
  // Without colours: the default grey.
  EXPECT_EQ(RenderSnapshot(cloud, {}, o).at(100, 50)[1], o.default_colour[1]);
}

TEST(Snapshot, PngRoundTripsAndIsNotOverwrittenWithoutForce) {
  testing::TempDir tmp;
  const RgbImage image = RenderSnapshot(Quad(), kQuadColours, SmallOptions());
  const std::filesystem::path path = tmp.path() / "quad.png";
  WritePngRgb8(path, image, false);
  const RgbImage back = ReadPngRgb8(path);
  EXPECT_EQ(back.width, image.width);
  EXPECT_EQ(back.height, image.height);
  EXPECT_EQ(back.pixels, image.pixels);
  EXPECT_NE(ErrorOf([&] { WritePngRgb8(path, image, false); }).find("--force"), std::string::npos);
  EXPECT_NO_THROW(WritePngRgb8(path, image, true));
  EXPECT_EQ(testing::ListEntries(tmp.path()), std::vector<std::string>{"quad.png"});
}

// The named views are the documented directions; bad names and options are InputErrors naming
// their key.
TEST(Snapshot, ViewNamesAndBadOptions) {
  EXPECT_EQ(ViewDirectionFromName("front"), Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(ViewDirectionFromName("top"), Eigen::Vector3d(0, 1, 0));
  EXPECT_TRUE(ViewDirectionFromName("iso").isApprox(Eigen::Vector3d(-1, 1, 1).normalized()));
  EXPECT_EQ(ViewDirectionFromName("1,-2,0.5"), Eigen::Vector3d(1, -2, 0.5));
  for (const char* bad : {"side", "0,0,0", "1,2", "1,2,3,4", "1,x,3", ""}) {
    EXPECT_NE(ErrorOf([&] { ViewDirectionFromName(bad); }).find("snapshot.view"), std::string::npos)
        << bad;
  }
  SnapshotOptions o;
  o.width = 0;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("snapshot.width"), std::string::npos);
  o = SnapshotOptions{};
  o.supersampling = 9;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("snapshot.supersampling"), std::string::npos);
  o = SnapshotOptions{};
  o.vertical_fov_deg = 180;
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("snapshot.vertical_fov_deg"), std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              RenderSnapshot(Quad(), {{1, 2, 3}}, SnapshotOptions{});
            }).find("colours"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf([&] { RenderSnapshot(TriangleMesh{}, {}, SnapshotOptions{}); }).find("no vertex"),
      std::string::npos);
}

}  // namespace
}  // namespace aquatof
