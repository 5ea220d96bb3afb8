// The CW-ToF measurement: correlation samples, phase decoding, unwrapping and its tests.
#include "aquatof/core/tof.h"

#include <gtest/gtest.h>

#include <cmath>

namespace aquatof {
namespace {

const SensorNoiseOptions kNoise{};

DecodedPixel Measure(const ModulationOptions& mod, const PhasorTriple& p, double dc, bool noisy,
                     std::uint64_t key, const DecoderOptions& dec = DecoderOptions{}) {
  const Correlations c = MakeCorrelations(p, dc, kNoise, noisy, RandomStream(key));
  return Decode(c, mod, kNoise, dec, 1.0);
}

TEST(Tof, UnambiguousRangeOfTheKinect) {
  // Oracle: c / (2 * 8 MHz) for 80, 16 and 120 MHz (their gcd is 8 MHz): 18.74 m in air.
  const ModulationOptions mod;
  EXPECT_NEAR(mod.UnambiguousPath_m(), mod.speed_of_light_m_per_s / 16e6, 1e-9);
  EXPECT_NEAR(mod.UnambiguousPath_m(), 18.73, 0.02);
}

TEST(Tof, CorrelationSamplesFollowTheModel) {
  // Oracle: physics.md section 3, m_k = B + A cos(phi + 2 pi k / 3).
  const ModulationOptions mod;
  const double path = 1.1, a = 500;
  const PhasorTriple p = ReturnPhasors(mod, path, a);
  const Correlations c = MakeCorrelations(p, a, kNoise, false, RandomStream(1));
  for (int f = 0; f < kNumFrequencies; ++f) {
    const double phi = 2 * kPi * mod.frequency_hz[f] * 2 * path / mod.speed_of_light_m_per_s;
    for (int k = 0; k < kNumPhaseSteps; ++k)
      EXPECT_NEAR(c.m[f][k], a + kNoise.ambient_e + a * std::cos(phi + 2 * kPi * k / 3), 1e-9);
  }
}

TEST(Tof, NoiselessDecodingIsExactOverTheWholeUnambiguousRange) {
  // Oracle: a single return decodes to its own path (unwrapping over 0.1 .. 18.6 m).
  const ModulationOptions mod;
  DecoderOptions dec;
  dec.max_z_m = 100;
  dec.min_z_m = 0;
  for (double path = 0.1; path < 18.6; path += 0.0731) {
    const DecodedPixel d = Measure(mod, ReturnPhasors(mod, path, 1000), 1000, false, 0, dec);
    ASSERT_EQ(d.reason, InvalidReason::kValid) << path;
    EXPECT_NEAR(d.path_m, path, 1e-9);
    EXPECT_NEAR(d.amplitude_dn[0], 1000 / kNoise.gain_e_per_dn, 1e-9);
    EXPECT_LT(d.residual_rad, 1e-9);
  }
}

TEST(Tof, ReportedRangeLimits) {
  // Oracle: the device's 0.5 .. 4.5 m limits on reported Z (z_per_path = 1 here).
  const ModulationOptions mod;
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 0.49, 1000), 1000, false, 0).reason,
            InvalidReason::kTooNear);
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 0.51, 1000), 1000, false, 0).reason,
            InvalidReason::kValid);
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 4.49, 1000), 1000, false, 0).reason,
            InvalidReason::kValid);
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 4.51, 1000), 1000, false, 0).reason,
            InvalidReason::kTooFar);
}

TEST(Tof, AmplitudeThresholds) {
  // Oracle: per-frequency threshold 3 DN and summed threshold 10 DN (gain 16 e-/DN): a return of
  // 2.9 DN fails the first, 3.2 DN per frequency fails the second (9.6 < 10), 3.4 passes both.
  const ModulationOptions mod;
  const double g = kNoise.gain_e_per_dn;
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 1.0, 2.9 * g), 2.9 * g, false, 0).reason,
            InvalidReason::kLowAmplitude);
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 1.0, 3.2 * g), 3.2 * g, false, 0).reason,
            InvalidReason::kLowAmplitude);
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 1.0, 3.4 * g), 3.4 * g, false, 0).reason,
            InvalidReason::kValid);
  DecoderOptions ideal;
  ideal.apply_amplitude_thresholds = false;
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 1.0, 0.1), 0.1, false, 0, ideal).reason,
            InvalidReason::kValid);
}

TEST(Tof, MixedReturnsFlyOrAreRejected) {
  // Oracle: returns add as phasors. Two returns 0.3 m apart decode to a path between them (a
  // flying pixel); 0.6 m apart the three frequencies imply different paths, beyond the 35 degree
  // tolerance, and the pixel is rejected. (Equal strengths are a degenerate case: the phasor
  // sum then has exactly the mean phase at every frequency.)
  const ModulationOptions mod;
  auto mix = [&](double d2, double a2) {
    PhasorTriple p = ReturnPhasors(mod, 1.0, 2000);
    const PhasorTriple q = ReturnPhasors(mod, d2, a2);
    for (int f = 0; f < kNumFrequencies; ++f) p[f] += q[f];
    return Measure(mod, p, 2000 + a2, false, 0);
  };
  const DecodedPixel near = mix(1.3, 1200);
  EXPECT_EQ(near.reason, InvalidReason::kValid);
  EXPECT_GT(near.path_m, 1.0);
  EXPECT_LT(near.path_m, 1.3);
  const DecodedPixel far = mix(1.6, 1600);
  EXPECT_EQ(far.reason, InvalidReason::kInconsistent);
  EXPECT_GT(far.residual_rad, 35 * kPi / 180);
}

TEST(Tof, SaturationIsReported) {
  const ModulationOptions mod;
  EXPECT_EQ(Measure(mod, ReturnPhasors(mod, 1.0, 6e4), 6e4, false, 0).reason,
            InvalidReason::kSaturated);
}

TEST(Tof, DepthNoiseMatchesTheShotNoisePrediction) {
  // Oracle: first-order propagation of independent Gaussian sample noise, variance
  // sigma_k^2 = m_k + read^2, through the three-step demodulation. With x_k = phi + 2 pi k / 3,
  // d(phi) = -sum_k dm_k sin(x_k) / (1.5 A), so
  //   var(phi) = [1.5 (B + read^2) - 0.75 A cos(3 phi)] / (2.25 A^2)
  // (sum sin^2 x_k = 3/2, sum cos(x_k) sin^2(x_k) = -(3/4) cos(3 phi)), per frequency, then the
  // decoder's inverse-variance fusion of the three paths with weights (A / W_f)^2.
  // Tolerance 6 %: the std of N = 4000 samples has 1.1 % relative error, and the decoder's
  // weights assume equal phase variances, which the cos(3 phi) term breaks by a few %.
  const ModulationOptions mod;
  const double a = 2000, path = 1.3;
  const PhasorTriple p = ReturnPhasors(mod, path, a);
  const int n = 4000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const DecodedPixel d = Measure(mod, p, a, true, static_cast<std::uint64_t>(i) + 17);
    ASSERT_EQ(d.reason, InvalidReason::kValid);
    sum += d.path_m;
    sum2 += d.path_m * d.path_m;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double b = a + kNoise.ambient_e + kNoise.read_noise_e * kNoise.read_noise_e;
  // Weighted fusion: L = sum w_f L_f / sum w_f with w_f = 1 / W_f^2 (equal amplitudes).
  double wsum = 0, var_num = 0;
  for (int f = 0; f < kNumFrequencies; ++f) {
    const double phi = std::arg(p[f]);
    const double var_phi = (1.5 * b - 0.75 * a * std::cos(3 * phi)) / (2.25 * a * a);
    const double w = 1 / (mod.WrapPath_m(f) * mod.WrapPath_m(f));
    const double var_l = var_phi * std::pow(mod.WrapPath_m(f) / (2 * kPi), 2);
    wsum += w;
    var_num += w * w * var_l;
  }
  const double predicted = std::sqrt(var_num) / wsum;
  EXPECT_NEAR(sd, predicted, 0.06 * predicted);
  EXPECT_NEAR(mean, path, 3 * predicted / std::sqrt(n) + 1e-6);
}

TEST(Tof, NoiseIsDeterministicPerKey) {
  // Oracle: counter-based RNG: the same key gives the same samples, another key differs.
  const ModulationOptions mod;
  const PhasorTriple p = ReturnPhasors(mod, 1.0, 500);
  const Correlations a = MakeCorrelations(p, 500, kNoise, true, RandomStream(7));
  const Correlations b = MakeCorrelations(p, 500, kNoise, true, RandomStream(7));
  const Correlations c = MakeCorrelations(p, 500, kNoise, true, RandomStream(8));
  EXPECT_EQ(a.m, b.m);
  EXPECT_NE(a.m, c.m);
}

}  // namespace
}  // namespace aquatof
