// The simulated Kinect v2 against what the thesis and Kinect v2 characterisations report:
// under-water working range and ToF scale (thesis Table 3.2, Fig. 4.1), in-air depth noise,
// dark materials (thesis Table 4.3). Tolerances are stated per test.
#include <gtest/gtest.h>

#include <cmath>

#include "aquatof/core/media.h"
#include "sim_test_util.h"

namespace aquatof {
namespace {

using testing::MakeRenderer;
using testing::Roi;
using testing::WallScene;

struct PatchStats {
  double valid_fraction = 0;
  double mean_z = 0;
  double mean_true_z = 0;
};

// Valid fraction and mean reported Z of a square patch over several frames.
PatchStats Patch(const Renderer& r, int cu, int cv, int half, int frames) {
  PatchStats s;
  int valid = 0, total = 0;
  for (int f = 0; f < frames; ++f) {
    const RenderedFrame fr = r.Render(f, Rigid3{});
    for (int v = cv - half; v <= cv + half; ++v)
      for (int u = cu - half; u <= cu + half; ++u) {
        const std::size_t i = fr.index(u, v);
        ++total;
        s.mean_true_z += static_cast<double>(fr.true_z[i]);
        if (fr.depth_m[i] > 0) {
          ++valid;
          s.mean_z += static_cast<double>(fr.depth_m[i]);
        }
      }
  }
  s.valid_fraction = static_cast<double>(valid) / total;
  s.mean_z = valid ? s.mean_z / valid : 0;
  s.mean_true_z /= total;
  return s;
}

PatchStats CentrePatchUnderWater(double distance_m, double albedo) {
  auto sr = MakeRenderer(WallScene(distance_m, albedo), {}, Roi(236, 192, 41, 41));
  return Patch(*sr.renderer, 256, 212, 20, 3);
}

TEST(Measurement, UnderWaterWorkingRangeAtTheImageCentre) {
  // Oracle: thesis section 4.2.1 / Fig. 4.1: valid from about 0.375 m actual (0.5 m reported,
  // the device limit) to about 0.65 m actual under water; nothing at 0.85 m. Tolerances: the
  // near edge to +-1 cm (0.36 m: none valid, 0.39 m: all valid); "about 0.65": at least 80 %
  // valid at 0.64 m and at most 20 % at 0.72 m; none at 0.85 m.
  EXPECT_EQ(CentrePatchUnderWater(0.36, 0.5).valid_fraction, 0.0);
  EXPECT_GT(CentrePatchUnderWater(0.39, 0.5).valid_fraction, 0.99);
  EXPECT_GT(CentrePatchUnderWater(0.50, 0.5).valid_fraction, 0.99);
  EXPECT_GT(CentrePatchUnderWater(0.64, 0.5).valid_fraction, 0.80);
  EXPECT_LT(CentrePatchUnderWater(0.72, 0.5).valid_fraction, 0.20);
  EXPECT_EQ(CentrePatchUnderWater(0.85, 0.5).valid_fraction, 0.0);
}

TEST(Measurement, UnderWaterReportedZIsAbout134TimesTheActualDistance) {
  // Oracle: thesis Table 3.2 (actual = 0.75 x measured, i.e. x1.333) and the group indices of
  // media.h relative to air (water about 1.341, PMMA 1.496, at 850 nm and 20 C): the housing adds
  // 2 mm + n_g,PMMA x 3 mm of path for 5 mm of distance. Tolerance 0.01 on the ratio (noise
  // averages out over 5043 pixel-frames).
  const double n_water = WaterOpticsRelativeToAir(850e-9, 20.0, 0.0).n_group;
  const double n_pmma = PmmaOpticsRelativeToAir(850e-9, 20.0).n_group;
  for (double d : {0.4, 0.5, 0.6}) {
    const PatchStats s = CentrePatchUnderWater(d, 0.5);
    EXPECT_NEAR(s.mean_z / s.mean_true_z, 1.34, 0.01) << d;
    const double expected = 0.002 + n_pmma * 0.003 + n_water * (d - 0.005);
    EXPECT_NEAR(s.mean_z, expected, 0.002) << d;  // ~0.2 % of the path: quantisation + noise
  }
}

double TemporalStdMm(const std::string& scene, int u0, int v0, int n, int frames) {
  auto sr = MakeRenderer(scene, {}, Roi(u0, v0, n, n));
  const Renderer& r = *sr.renderer;
  std::vector<double> sum(static_cast<std::size_t>(n * n)), sum2(sum.size());
  std::vector<int> count(sum.size());
  for (int f = 0; f < frames; ++f) {
    const RenderedFrame fr = r.Render(f, Rigid3{});
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double z = static_cast<double>(fr.depth_m[fr.index(u0 + i, v0 + j)]);
        const std::size_t k = static_cast<std::size_t>(j * n + i);
        if (z > 0) {
          sum[k] += z;
          sum2[k] += z * z;
          ++count[k];
        }
      }
  }
  double sd = 0;
  int pixels = 0;
  for (std::size_t k = 0; k < sum.size(); ++k) {
    if (count[k] < frames / 2) continue;
    const double m = sum[k] / count[k];
    sd += std::sqrt(std::max(0.0, sum2[k] / count[k] - m * m));
    ++pixels;
  }
  EXPECT_GT(pixels, n * n / 2);
  return pixels ? 1e3 * sd / pixels : 0;
}

TEST(Measurement, DepthNoiseInAirWithoutHousing) {
  // Oracle: Kinect v2 characterisations (physics.md section 5): a rho = 0.5 wall at 1 m shows a
  // temporal depth standard deviation of roughly 1-2 mm; the issue asks for 0.5-3 mm at the
  // centre, larger at 3 m and toward the corners (less light: emitter profile, vignetting, 1/r^2).
  const int frames = 40;
  const double centre_1m = TemporalStdMm(WallScene(1.0, 0.5, "air", false), 251, 207, 10, frames);
  const double corner_1m = TemporalStdMm(WallScene(1.0, 0.5, "air", false), 15, 15, 10, frames);
  const double centre_3m = TemporalStdMm(WallScene(3.0, 0.5, "air", false), 251, 207, 10, frames);
  RecordProperty("centre_1m_mm", std::to_string(centre_1m));
  RecordProperty("corner_1m_mm", std::to_string(corner_1m));
  RecordProperty("centre_3m_mm", std::to_string(centre_3m));
  EXPECT_GT(centre_1m, 0.5);
  EXPECT_LT(centre_1m, 3.0);
  EXPECT_GT(centre_3m, 1.5 * centre_1m);
  EXPECT_GT(corner_1m, 1.2 * centre_1m);
}

TEST(Measurement, BlackRubberDropsOutUnderWaterWhereWhiteDoesNot) {
  // Oracle: thesis Table 4.3: black rubber (albedo ~0.02) returns no depth under water; a white
  // (0.9) surface at the same place, 0.5 m, does.
  EXPECT_LT(CentrePatchUnderWater(0.5, 0.02).valid_fraction, 0.02);
  EXPECT_GT(CentrePatchUnderWater(0.5, 0.9).valid_fraction, 0.99);
  // The same rubber object, the builtin black shoe, also drops out.
  auto shoe = MakeRenderer(
      "format: aquatof-scene/1\nhousing: {air_gap_m: 0.002}\nmedium: {kind: water}\n"
      "objects:\n  - asset: builtin:black_rubber_shoe\n    pose: {translation_m: [0, 0, 0.5]}\n",
      {}, Roi(226, 192, 61, 41));
  EXPECT_LT(Patch(*shoe.renderer, 256, 212, 20, 2).valid_fraction, 0.02);
}

}  // namespace
}  // namespace aquatof
