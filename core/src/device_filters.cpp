#include "aquatof/core/device_filters.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "aquatof/core/error.h"

namespace aquatof {

namespace {

constexpr double kLog2E = 1.4426950408889634;

}  // namespace

namespace {

// One frequency's measurement of one pixel: I + iQ, its squared norm and its direction (zero
// when the norm is).
struct Measurement {
  double re = 0, im = 0, norm2 = 0, ux = 0, uy = 0;
};

// exp(-x) for x in [0, x_max], from a table of 4096 steps h with linear interpolation (relative
// error below h^2 / 8: 4e-7 at the default exponent, x_max = 7.2): the filter evaluates it 8
// times per pixel and frequency.
class ExpTable {
 public:
  explicit ExpTable(double x_max) : x_max_(std::max(x_max, 1e-12)), scale_(kSize / x_max_) {
    for (int k = 0; k <= kSize + 1; ++k) value_[k] = std::exp(-k / scale_);
  }
  double operator()(double x) const {
    const double t = std::min(x, x_max_) * scale_;
    const int k = static_cast<int>(t);
    return value_[k] + (t - k) * (value_[k + 1] - value_[k]);
  }

 private:
  static constexpr int kSize = 4096;
  double x_max_, scale_;
  std::array<double, kSize + 2> value_{};
};

}  // namespace

void BilateralFilter(const DemodulatedImage& in, const DeviceFilterOptions& options,
                     double gain_e_per_dn, DemodulatedImage* out,
                     std::vector<std::uint8_t>* edge_ok) {
  const std::size_t n = static_cast<std::size_t>(in.width) * in.height;
  if (in.px.size() != n)
    throw RuntimeError("BilateralFilter: image size does not match its dimensions");
  *out = in;
  edge_ok->assign(n, 1);
  // The 3 x 3 spatial kernel, row-major from (-1, -1); only ratios matter.
  std::array<double, 9> g{};
  for (int j = 0; j < 9; ++j) {
    const int dx = j % 3 - 1, dy = j / 3 - 1;
    g[j] = std::exp(-(dx * dx + dy * dy) /
                    (2.0 * options.bilateral_sigma_px * options.bilateral_sigma_px));
  }
  // |I + iQ| = 1.5 amplitude in electrons.
  const double threshold_iq = 1.5 * options.bilateral_amplitude_threshold_dn * gain_e_per_dn;
  const double threshold2 = threshold_iq * threshold_iq;
  const double decay = options.bilateral_exponent * kLog2E;  // d is in [0, 1]
  const ExpTable exp_minus(decay);
  // A saturated pixel has no usable measurement (zero), as the device's.
  std::vector<std::array<Measurement, kNumFrequencies>> m(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i < r.end(); ++i) {
                        if (in.px[i].saturated) continue;
                        for (int f = 0; f < kNumFrequencies; ++f) {
                          Measurement& x = m[i][f];
                          x.re = in.px[i].iq[f].real();
                          x.im = in.px[i].iq[f].imag();
                          x.norm2 = x.re * x.re + x.im * x.im;
                          const double inv = x.norm2 > 0 ? 1.0 / std::sqrt(x.norm2) : 0.0;
                          x.ux = x.re * inv;
                          x.uy = x.im * inv;
                        }
                      }
                    });
  // One pixel and frequency: the weighted mean into `filtered`, the sum of the accepted
  // neighbours' d returned.
  auto filter = [&](int u, int v, int f, Phasor* filtered) {
    const Measurement& c = m[in.index(u, v)][f];
    // A pixel below the threshold takes all its neighbours, unweighted by phase.
    const bool bright = c.norm2 >= threshold2;
    const double min_norm2 = bright ? threshold2 : 0.0;
    double re = g[4] * c.re, im = g[4] * c.im, weight_sum = g[4], distance_sum = 0;
    for (int j = 0; j < 9; ++j) {
      if (j == 4) continue;
      const Measurement& o = m[in.index(u + j % 3 - 1, v + j / 3 - 1)][f];
      if (o.norm2 < min_norm2) continue;
      // d = (1 - cos(phase difference)) / 2; undefined phases count as uncorrelated.
      const double d = c.norm2 > 0 && o.norm2 > 0 ? 0.5 * (1.0 - (c.ux * o.ux + c.uy * o.uy)) : 0.5;
      const double w = bright ? g[j] * exp_minus(decay * d) : g[j];
      re += w * o.re;
      im += w * o.im;
      weight_sum += w;
      distance_sum += d;
    }
    *filtered = Phasor(re / weight_sum, im / weight_sum);
    return distance_sum;
  };
  // Rows are independent (each reads `m`, writes its own pixels): the same bytes on any number
  // of threads.
  tbb::parallel_for(tbb::blocked_range<int>(1, std::max(1, in.height - 1), 8),
                    [&](const tbb::blocked_range<int>& rows) {
                      for (int v = rows.begin(); v < rows.end(); ++v)
                        for (int u = 1; u + 1 < in.width; ++u) {
                          const std::size_t i = in.index(u, v);
                          bool passed = true;
                          for (int f = 0; f < kNumFrequencies; ++f)
                            passed &=
                                filter(u, v, f, &out->px[i].iq[f]) < options.bilateral_max_edge;
                          (*edge_ok)[i] = passed ? 1 : 0;
                        }
                    });
}

std::vector<std::uint8_t> EdgeAwareFilter(int width, int height, const std::vector<double>& z_m,
                                          const std::vector<double>& amplitude_sum_dn,
                                          const std::vector<std::uint8_t>* edge_ok,
                                          const DeviceFilterOptions& options) {
  const std::size_t n = static_cast<std::size_t>(width) * height;
  if (z_m.size() != n || amplitude_sum_dn.size() != n || (edge_ok && edge_ok->size() != n))
    throw RuntimeError("EdgeAwareFilter: channel sizes do not match the frame");
  std::vector<std::uint8_t> removed(n, 0);
  auto passed = [&](std::size_t i) { return edge_ok == nullptr || (*edge_ok)[i] != 0; };
  tbb::parallel_for(
      tbb::blocked_range<int>(1, std::max(1, height - 1), 8),
      [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
          for (int u = 1; u + 1 < width; ++u) {
            const std::size_t i = static_cast<std::size_t>(v) * width + u;
            const double z = z_m[i];
            if (!(z > 0)) continue;
            double a_sum = 0, a_sum2 = 0, z_min = z, z_max = z;
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const std::size_t k = static_cast<std::size_t>(v + dy) * width + (u + dx);
                a_sum += amplitude_sum_dn[k];
                a_sum2 += amplitude_sum_dn[k] * amplitude_sum_dn[k];
                if (k == i || !(z_m[k] > 0) || !passed(k)) continue;
                z_min = std::min(z_min, z_m[k]);
                z_max = std::max(z_max, z_m[k]);
              }
            const double a_std = std::sqrt(std::max(0.0, 9.0 * a_sum2 - a_sum * a_sum)) / 9.0;
            const double relative_std =
                a_std / std::max(a_sum / 9.0, options.edge_amplitude_mean_min_dn);
            const double behind_nearest = z - z_min, before_farthest = z_max - z;
            const bool mixed =
                relative_std >= options.edge_amplitude_relative_std &&
                behind_nearest > options.edge_near_delta_m &&
                before_farthest > options.edge_far_delta_m &&
                std::max(behind_nearest, before_farthest) > options.edge_max_delta_m &&
                0.5 * (behind_nearest + before_farthest) > options.edge_mean_delta_m;
            removed[i] = mixed || !passed(i) ? 1 : 0;
          }
      });
  return removed;
}

void DecodeImage(const DemodulatedImage& in, const std::vector<std::uint8_t>& measured,
                 const std::vector<double>& z_per_path, const Decoder& decoder,
                 const DeviceFilterOptions& options, double gain_e_per_dn, DecodedImage* out) {
  DemodulatedImage filtered;
  std::vector<std::uint8_t> edge_ok;
  const DemodulatedImage* source = &in;
  if (options.bilateral) {
    BilateralFilter(in, options, gain_e_per_dn, &filtered, &edge_ok);
    source = &filtered;
  }
  const std::size_t n = in.px.size();
  out->z_m.assign(n, 0.0);
  out->reason.assign(n, InvalidReason::kNoReturn);
  std::vector<double> amplitude_sum(n, 0.0);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, in.height, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int v = rows.begin(); v < rows.end(); ++v)
          for (int u = 0; u < in.width; ++u) {
            const std::size_t i = in.index(u, v);
            if (!measured[i]) continue;
            const DecodedPixel d = decoder(source->px[i], z_per_path[i]);
            out->reason[i] = d.reason;
            if (d.reason == InvalidReason::kValid) out->z_m[i] = d.z_m;
            amplitude_sum[i] = d.amplitude_dn[0] + d.amplitude_dn[1] + d.amplitude_dn[2];
          }
      });
  if (!options.edge) return;
  const std::vector<std::uint8_t> removed =
      EdgeAwareFilter(in.width, in.height, out->z_m, amplitude_sum,
                      options.bilateral ? &edge_ok : nullptr, options);
  for (std::size_t i = 0; i < n; ++i)
    if (measured[i] && removed[i]) {
      out->reason[i] = InvalidReason::kEdgeFilter;
      out->z_m[i] = 0.0;
    }
}

}  // namespace aquatof
