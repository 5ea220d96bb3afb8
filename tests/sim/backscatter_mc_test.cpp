// The renderer's volume backscatter against an independent Monte-Carlo path tracer
// (tests/common/volume_mc.h): the same emitter (at its offset, with its profile), the same pixel
// rays through the same port, the same phase function.
#include <gtest/gtest.h>

#include <cmath>

#include "common/volume_mc.h"
#include "sim_test_util.h"

namespace aquatof {
namespace {

using testing::MakeRenderer;
using testing::Roi;
using testing::VolumeMc;
using testing::VolumeMcOptions;

const char* const kOpenWater =
    "format: aquatof-scene/1\n"
    "housing: {air_gap_m: 0.002, port: {material: pmma, thickness_m: 0.003}}\n"
    "medium: {kind: water}\nobjects: []\n"
    "render: {noise: false, multipath: false}\n";

// The renderer's backscatter phasor (electrons, before the modulation contrast) and DC at a
// pixel of a noiseless open-water frame, from its raw correlations: I + iQ = 1.5 contrast P
// (core/tof.h) and the samples' mean is DC + ambient.
struct RenderedBackscatter {
  PhasorTriple phasor{};
  double dc = 0;
};
RenderedBackscatter FromRaw(const RenderedFrame& f, int u, int v, const SensorNoiseOptions& n) {
  Correlations c;
  double mean = 0;
  for (int fi = 0; fi < kNumFrequencies; ++fi)
    for (int k = 0; k < kNumPhaseSteps; ++k) {
      c.m[fi][k] = static_cast<double>(f.raw[static_cast<std::size_t>(fi * 3 + k)][f.index(u, v)]) *
                   n.gain_e_per_dn;
      mean += c.m[fi][k] / kNumCorrelationImages;
    }
  const Demodulated d = Demodulate(c);
  RenderedBackscatter out;
  for (int fi = 0; fi < kNumFrequencies; ++fi)
    out.phasor[fi] = d.iq[fi] / (1.5 * n.modulation_contrast);
  out.dc = mean - n.ambient_e;
  return out;
}

// Oracle: the Monte-Carlo estimate of single scattering (an unbiased estimator of the same
// integral, physics.md section 5) agrees with the renderer's tabulated integral per frequency,
// real and imaginary parts and the DC, within 4 standard errors of the estimate (the sample
// standard deviation over sqrt(paths)); the table's own quadrature error (0.5 % at most, at
// grid nodes far less) is added to the tolerance. Pixels on the table's 8-px grid: the centre,
// the left and right thirds (the emitter sits 45 mm to the right) and a corner. 2 waters.
TEST(BackscatterMc, SingleScatteringMatchesTheRenderer) {
  const int pixels[4][2] = {{256, 208}, {96, 208}, {416, 208}, {64, 48}};
  for (const double b : {0.2, 2.0}) {
    RenderSettings settings = Roi(64, 48, 360, 170);
    settings.raw = true;
    auto sr = MakeRenderer(kOpenWater, {"medium.scattering_per_m=" + std::to_string(b)}, settings);
    const RenderedFrame frame = sr.renderer->Render(0, Rigid3{});
    const VolumeMc mc(sr.renderer->camera(), sr.scene.sensor.radiometry, sr.renderer->modulation());
    VolumeMcOptions o;
    o.paths = 40000;
    for (const auto& p : pixels) {
      const RenderedBackscatter r = FromRaw(frame, p[0], p[1], sr.scene.sensor.noise);
      const auto e = mc.Pixel(p[0], p[1], o).first;
      const std::string where =
          "b " + std::to_string(b) + " pixel " + std::to_string(p[0]) + "," + std::to_string(p[1]);
      ASSERT_GT(r.dc, 0) << where;
      EXPECT_NEAR(e.dc, r.dc, 4 * e.se_dc + 5e-3 * r.dc) << where;
      EXPECT_LT(e.se_dc, 0.02 * e.dc) << where;  // the check has teeth: 2 % standard error
      for (int f = 0; f < kNumFrequencies; ++f) {
        const double scale = 5e-3 * std::abs(r.phasor[f]);
        EXPECT_NEAR(e.re[f], r.phasor[f].real(), 4 * e.se_re[f] + scale) << where << " f " << f;
        EXPECT_NEAR(e.im[f], r.phasor[f].imag(), 4 * e.se_im[f] + scale) << where << " f " << f;
      }
    }
  }
}

// Oracle: the multiple-scattering estimate is unbiased only if the sampled directions follow
// the phase function the next-event estimate evaluates. The phase function integrates to 1 over
// the sphere (midpoint rule in mu, 2e5 bins), and the fraction of sampled directions in each of
// 20 bins of mu matches the integral of the phase function over the bin within 4 binomial
// standard errors; the backward hemisphere carries b_b / b.
TEST(BackscatterMc, SampledDirectionsFollowThePhaseFunction) {
  auto sr = MakeRenderer(kOpenWater, {"medium.scattering_per_m=1"}, Roi(256, 208, 1, 1, true));
  const VolumeMc mc(sr.renderer->camera(), sr.scene.sensor.radiometry, sr.renderer->modulation());
  const double g = 0.92;
  double total = 0, backward = 0;
  const int nq = 200000;
  for (int i = 0; i < nq; ++i) {
    const double mu = -1.0 + (i + 0.5) * 2.0 / nq;
    const double w = 2.0 * kPi * mc.Phase(mu, g) * 2.0 / nq;
    total += w;
    if (mu < 0) backward += w;
  }
  EXPECT_NEAR(total, 1.0, 1e-4);
  EXPECT_NEAR(backward, sr.scene.sensor.radiometry.backscatter_fraction, 1e-6);
  // Sampled cosines, binned: 20 bins of equal width in mu.
  const int n = 200000, bins = 20;
  std::array<int, bins> count{};
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d s =
        mc.SampleForTest(d, RandomStream(7, static_cast<std::uint64_t>(k)), g);
    const int bin = std::min(bins - 1, static_cast<int>((s.dot(d) + 1.0) * 0.5 * bins));
    ++count[static_cast<std::size_t>(bin)];
  }
  for (int bin = 0; bin < bins; ++bin) {
    double p = 0;
    const int sub = 2000;
    for (int i = 0; i < sub; ++i) {
      const double mu = -1.0 + (bin + (i + 0.5) / sub) * 2.0 / bins;
      p += 2.0 * kPi * mc.Phase(mu, g) * 2.0 / bins / sub;
    }
    const double expected = p * n, se = std::sqrt(n * p * (1 - p));
    EXPECT_NEAR(count[static_cast<std::size_t>(bin)], expected, 4 * se + 1) << "bin " << bin;
  }
}

}  // namespace
}  // namespace aquatof
