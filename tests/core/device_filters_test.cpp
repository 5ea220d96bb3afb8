// The device's bilateral and edge-aware filters (core/device_filters.h).
#include "aquatof/core/device_filters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "aquatof/core/error.h"

namespace aquatof {
namespace {

constexpr double kGain = 16.0;  // electrons per DN, SensorNoiseOptions' default

// The demodulated sums of a return of `strength` electrons at one-way path `path_m`: the
// correlation samples of the return, demodulated (I + iQ = 1.5 x the phasor).
Demodulated ReturnAt(double path_m, double strength) {
  const ModulationOptions mod;
  const PhasorTriple p = ReturnPhasors(mod, path_m, strength);
  Demodulated d;
  for (int f = 0; f < kNumFrequencies; ++f) d.iq[f] = 1.5 * p[f];
  return d;
}

DemodulatedImage Uniform(int w, int h, const Demodulated& d) {
  DemodulatedImage im;
  im.width = w;
  im.height = h;
  im.px.assign(static_cast<std::size_t>(w) * h, d);
  return im;
}

double Std(const std::vector<double>& x) {
  double m = 0, m2 = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  for (double v : x) m2 += (v - m) * (v - m);
  return std::sqrt(m2 / static_cast<double>(x.size() - 1));
}

TEST(DeviceFilters, BilateralReducesIndependentNoiseAsItsKernelPredicts) {
  // Oracle: on a flat wall at high SNR the phase weights are ~1 (d ~ 1e-5), so the filtered
  // measurement is the Gaussian-weighted mean of 9 independent ones: its noise standard deviation
  // is sqrt(sum g^2) / sum g = 0.3336 of a single pixel's (sigma 3 px). The estimate of that
  // ratio from 126^2 pixels (neighbouring outputs are correlated: ~126^2 / 9 independent ones)
  // has a relative standard error of ~2.5 %; the tolerance is 4 of those.
  const int w = 128, h = 128;
  const double strength = 20000, sigma = strength / 100;  // SNR 100 per component
  DemodulatedImage im = Uniform(w, h, ReturnAt(1.2, strength));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.5 * sigma);
  for (Demodulated& d : im.px)
    for (Phasor& p : d.iq) p += Phasor(normal(rng), normal(rng));
  DemodulatedImage filtered;
  std::vector<std::uint8_t> edge_ok;
  const DeviceFilterOptions options;
  BilateralFilter(im, options, kGain, &filtered, &edge_ok);

  double g_sum = 0, g2_sum = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const double g = std::exp(-(dx * dx + dy * dy) / (2.0 * 3.0 * 3.0));
      g_sum += g;
      g2_sum += g * g;
    }
  const double predicted = std::sqrt(g2_sum) / g_sum;
  EXPECT_NEAR(predicted, 0.3336, 5e-4);
  const ModulationOptions mod;
  const Decoder decoder(mod, SensorNoiseOptions{}, DecoderOptions{});
  for (int f = 0; f < kNumFrequencies; ++f) {
    std::vector<double> before, after;
    for (int v = 1; v < h - 1; ++v)
      for (int u = 1; u < w - 1; ++u) {
        before.push_back(std::arg(im.px[im.index(u, v)].iq[f]));
        after.push_back(std::arg(filtered.px[im.index(u, v)].iq[f]));
        ASSERT_EQ(edge_ok[im.index(u, v)], 1);
      }
    EXPECT_NEAR(Std(after) / Std(before), predicted, 4 * 0.025 * predicted) << "frequency " << f;
  }
  // The same ratio on the decoded path (the fused phases).
  std::vector<double> path_before, path_after;
  for (int v = 1; v < h - 1; ++v)
    for (int u = 1; u < w - 1; ++u) {
      const DecodedPixel a = decoder(im.px[im.index(u, v)], 1.0);
      const DecodedPixel b = decoder(filtered.px[im.index(u, v)], 1.0);
      ASSERT_EQ(a.reason, InvalidReason::kValid);
      ASSERT_EQ(b.reason, InvalidReason::kValid);
      path_before.push_back(a.path_m);
      path_after.push_back(b.path_m);
    }
  EXPECT_NEAR(Std(path_after) / Std(path_before), predicted, 4 * 0.025 * predicted);
  // The border is copied unfiltered.
  EXPECT_EQ(filtered.px[im.index(0, 5)].iq[0], im.px[im.index(0, 5)].iq[0]);
  EXPECT_EQ(filtered.px[im.index(w - 1, h - 1)].iq[2], im.px[im.index(w - 1, h - 1)].iq[2]);
}

TEST(DeviceFilters, BilateralEdgeTestFlagsPixelsBesideADepthStep) {
  // Oracle: closed form. A step from 1.0 m to 1.5 m one-way path (columns < 8 and >= 8), no
  // noise. A pixel's accepted neighbours across the step each add d = (1 - cos(dphi)) / 2 with
  // dphi = 2 pi 0.5 m / W_f; at 120 MHz (W = 1.249 m) d = 0.90, so a pixel beside the step (3
  // neighbours across) sums 2.71 >= 2.5 and fails; at 80 MHz (W = 1.874 m) d = 0.55 and 16 MHz
  // 0.03. Pixels two columns away have none across and pass. Their own phase barely moves: the
  // across weights are exp(-5 log2(e) d) ~ 0.0015 at 120 MHz.
  const int w = 16, h = 8;
  DemodulatedImage im = Uniform(w, h, ReturnAt(1.0, 20000));
  for (int v = 0; v < h; ++v)
    for (int u = 8; u < w; ++u) im.px[im.index(u, v)] = ReturnAt(1.5, 20000);
  const ModulationOptions mod;
  double d_sum_120 = 0;
  {
    const double dphi = 2 * kPi * 0.5 / mod.WrapPath_m(2);
    d_sum_120 = 3 * 0.5 * (1 - std::cos(dphi));
  }
  ASSERT_GT(d_sum_120, 2.5);
  DemodulatedImage filtered;
  std::vector<std::uint8_t> edge_ok;
  BilateralFilter(im, DeviceFilterOptions{}, kGain, &filtered, &edge_ok);
  for (int v = 1; v < h - 1; ++v)
    for (int u = 1; u < w - 1; ++u) {
      const bool beside = u == 7 || u == 8;
      EXPECT_EQ(edge_ok[im.index(u, v)], beside ? 0 : 1) << u << "," << v;
    }
  // A larger max_edge lets them pass.
  DeviceFilterOptions tolerant;
  tolerant.bilateral_max_edge = d_sum_120 + 0.1;
  BilateralFilter(im, tolerant, kGain, &filtered, &edge_ok);
  EXPECT_EQ(edge_ok[im.index(7, 3)], 1);
  // At 120 MHz the phase of the pixel beside the step moves by less than 0.5 % of the step's
  // (at 16 MHz, d = 0.03 and the two sides do mix: the device blurs its coarse frequency).
  const double step = std::arg(ReturnAt(1.5, 1).iq[2] / ReturnAt(1.0, 1).iq[2]);
  const double moved = std::arg(filtered.px[im.index(7, 3)].iq[2] / im.px[im.index(7, 3)].iq[2]);
  EXPECT_LT(std::abs(moved), 0.005 * std::abs(step));
}

TEST(DeviceFilters, BilateralThresholdLeavesDarkNeighboursOut) {
  // Oracle: the filter's definition. A bright pixel among neighbours below the amplitude
  // threshold keeps its own value exactly (only it contributes); a dark pixel (below the
  // threshold) takes the Gaussian-weighted mean of all nine, unweighted by phase.
  const int w = 5, h = 5;
  DemodulatedImage im = Uniform(w, h, ReturnAt(1.0, 10));  // 10 e- << 3 DN x 16 e-/DN
  im.px[im.index(2, 2)] = ReturnAt(1.3, 20000);
  DemodulatedImage filtered;
  std::vector<std::uint8_t> edge_ok;
  BilateralFilter(im, DeviceFilterOptions{}, kGain, &filtered, &edge_ok);
  for (int f = 0; f < kNumFrequencies; ++f)
    EXPECT_EQ(filtered.px[im.index(2, 2)].iq[f], im.px[im.index(2, 2)].iq[f]);
  // The dark pixel (1, 1): its neighbours (0..2, 0..2) include the bright centre at offset
  // (+1, +1), a corner of its kernel.
  const double corner = std::exp(-2.0 / 18.0), edge = std::exp(-1.0 / 18.0);
  const double g_sum = 1 + 4 * edge + 4 * corner;
  for (int f = 0; f < kNumFrequencies; ++f) {
    const Phasor expected =
        ((g_sum - corner) * im.px[0].iq[f] + corner * im.px[im.index(2, 2)].iq[f]) / g_sum;
    EXPECT_NEAR(std::abs(filtered.px[im.index(1, 1)].iq[f] - expected), 0,
                1e-9 * std::abs(expected));
  }
}

// A 12 x 6 depth frame: columns < 6 at 1.0 m, >= 6 at 1.5 m, column 6 replaced by `mid`;
// summed amplitudes 1000 DN on the near side, 400 on the far, 700 in column 6.
struct Step {
  int w = 12, h = 6;
  std::vector<double> z, amplitude;
  explicit Step(double mid, bool varying_amplitude = true) {
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        z.push_back(u < 6 ? 1.0 : u == 6 ? mid : 1.5);
        amplitude.push_back(!varying_amplitude ? 700.0 : u < 6 ? 1000.0 : u == 6 ? 700.0 : 400.0);
      }
  }
  std::vector<std::uint8_t> Filter(const DeviceFilterOptions& o = {},
                                   const std::vector<std::uint8_t>* edge_ok = nullptr) const {
    return EdgeAwareFilter(w, h, z, amplitude, edge_ok, o);
  }
  std::size_t at(int u, int v) const { return static_cast<std::size_t>(v) * w + u; }
};

TEST(DeviceFilters, EdgeFilterRemovesMixedPixelsWhereItsThresholdsSay) {
  // Oracle: the thresholds' definitions, evaluated by hand. A column at 1.25 m between 1.0 and
  // 1.5 m is 0.25 m behind its nearest neighbour (> 0.05), 0.25 m before its farthest (> 0.03),
  // the amplitudes in its window vary by far more than 5 %: removed; the sides stay (0 behind the
  // nearest, or 0 before the farthest); the border rows and columns are kept.
  const Step mixed(1.25);
  const auto removed = mixed.Filter();
  for (int v = 0; v < mixed.h; ++v)
    for (int u = 0; u < mixed.w; ++u) {
      const bool expect = u == 6 && v >= 1 && v <= mixed.h - 2;
      EXPECT_EQ(removed[mixed.at(u, v)], expect ? 1 : 0) << u << "," << v;
    }
  // 0.04 m behind the near side: within edge_near_delta_m (0.05), kept; 0.02 m before the far
  // side: within edge_far_delta_m (0.03), kept.
  EXPECT_EQ(Step(1.04).Filter()[mixed.at(6, 2)], 0);
  EXPECT_EQ(Step(1.06).Filter()[mixed.at(6, 2)], 1);
  EXPECT_EQ(Step(1.48).Filter()[mixed.at(6, 2)], 0);
  EXPECT_EQ(Step(1.46).Filter()[mixed.at(6, 2)], 1);
  // Uniform amplitude (relative std 0 < 0.05): an edge in depth alone is not a mixed pixel.
  EXPECT_EQ(Step(1.25, false).Filter()[mixed.at(6, 2)], 0);
  // The thresholds are the options': a wider near band keeps the 1.06 m column.
  DeviceFilterOptions wide;
  wide.edge_near_delta_m = 0.07;
  EXPECT_EQ(Step(1.06).Filter(wide)[mixed.at(6, 2)], 0);
}

TEST(DeviceFilters, EdgeFilterRemovesPixelsThatFailedTheBilateralEdgeTest) {
  // Oracle: the definition: a pixel that failed the edge test is removed; a neighbour that
  // failed does not count in the window's nearest and farthest depth.
  const Step flat(1.0, false);  // 1.0 | 1.0 (column 6) | 1.5, uniform amplitude
  std::vector<std::uint8_t> edge_ok(flat.z.size(), 1);
  edge_ok[flat.at(3, 3)] = 0;
  const auto removed = flat.Filter({}, &edge_ok);
  EXPECT_EQ(removed[flat.at(3, 3)], 1);
  EXPECT_EQ(removed[flat.at(3, 2)], 0);
  // Column 6 at 1.25 between 1.0 and 1.5 with varying amplitude is removed; if the far-side
  // neighbours failed the edge test, its farthest neighbour is itself and it stays.
  const Step mixed(1.25);
  std::vector<std::uint8_t> far_failed(mixed.z.size(), 1);
  for (int v = 0; v < mixed.h; ++v) far_failed[mixed.at(7, v)] = 0;
  EXPECT_EQ(mixed.Filter({}, &far_failed)[mixed.at(6, 2)], 0);
}

TEST(DeviceFilters, OptionsAreChecked) {
  // Oracle: the documented ranges (a sigma or max_edge of 0 would divide by zero).
  DeviceFilterOptions o;
  EXPECT_NO_THROW(o.Check());
  o.bilateral_sigma_px = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.edge_near_delta_m = -1;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace aquatof
