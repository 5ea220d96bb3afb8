// Descattering from raw correlations (recon/descatter.h), ms per 512 x 424 frame on all TBB
// threads (2 here): the demodulation with the reference's subtraction against the demodulation
// alone (the subtraction's cost is the difference), the decoder alone, the decoder with the
// device's filters, and the whole frame with and without the subtraction, in one run. Timing
// never decides pass/fail (conventions.md 12).
//
//   build/bench/descatter_bench
//
// Frames: a wall whose one-way path varies from 0.55 to 0.75 m across the image, 2000-6000 e-
// of signal, a near-field phasor at 0.05 m of a third of it (backscatter), shot and read noise
// (core's MakeCorrelations), stored as DN floats as raw/NNNNNN.exr holds them; 4 frames cycled.
// The reference is one noiseless near-field frame. Decoder options and device filters: the
// defaults (filters on).
#include <benchmark/benchmark.h>

#include <vector>

#include "aquatof/core/rng.h"
#include "aquatof/recon/descatter.h"

namespace aquatof {
namespace {

constexpr int kWidth = 512;
constexpr int kHeight = 424;
constexpr int kFrames = 4;

struct Fixture {
  RawDecoding decoding;
  BackscatterReference reference;
  std::vector<ExrImage> raw;
  std::vector<double> z_per_path;
  Fixture() {
    const std::size_t n = static_cast<std::size_t>(kWidth) * kHeight;
    z_per_path.resize(n);
    reference.width = kWidth;
    reference.height = kHeight;
    reference.frames = 1;
    reference.iq.resize(n);
    const PhasorGenerator phasors(decoding.modulation);
    for (int f = 0; f < kFrames; ++f) {
      ExrImage img;
      img.width = kWidth;
      img.height = kHeight;
      img.channels.resize(kNumCorrelationImages);
      for (auto& c : img.channels) c.pixels.resize(n);
      for (int v = 0; v < kHeight; ++v)
        for (int u = 0; u < kWidth; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * kWidth + u;
          const double x = (u - 256.0) / 366.0, y = (v - 212.0) / 366.0;
          z_per_path[i] = 1.0 / std::sqrt(1.0 + x * x + y * y);
          const double path = 0.55 + 0.2 * u / kWidth;
          const double signal = 2000.0 + 4000.0 * v / kHeight;
          const PhasorTriple wall = phasors(path, signal);
          const PhasorTriple near = phasors(0.05, signal / 3);
          PhasorTriple sum;
          for (int k = 0; k < kNumFrequencies; ++k) sum[k] = wall[k] + near[k];
          if (f == 0)
            for (int k = 0; k < kNumFrequencies; ++k) reference.iq[i][k] = 1.5 * near[k];
          const Correlations c =
              MakeCorrelations(sum, signal * 4 / 3, decoding.noise, true,
                               RandomStream(3, static_cast<std::uint64_t>(f), i));
          for (int k = 0; k < kNumCorrelationImages; ++k)
            img.channels[static_cast<std::size_t>(k)].pixels[i] =
                static_cast<float>(c.m[k / 3][k % 3] / decoding.noise.gain_e_per_dn);
        }
      raw.push_back(std::move(img));
    }
  }
};

const Fixture& Data() {
  static const Fixture f;
  return f;
}

void MsPerFrame(benchmark::State& state) {
  state.counters["ms_per_frame"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-3,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// What descattering adds per frame: the raw samples demodulated (I + iQ per frequency) and the
// reference's offset subtracted, into the image the decoder takes.
void BM_DemodulateAndSubtract(benchmark::State& state) {
  const Fixture& d = Data();
  const RawDepthDecoder decode(d.decoding, d.z_per_path, kWidth, kHeight, &d.reference);
  DemodulatedImage out;
  std::vector<std::uint8_t> measured;
  int f = 0;
  for (auto _ : state) {
    decode.Demodulate(d.raw[static_cast<std::size_t>(f)], &out, &measured);
    benchmark::DoNotOptimize(out.px.data());
    f = (f + 1) % kFrames;
  }
  MsPerFrame(state);
}
BENCHMARK(BM_DemodulateAndSubtract)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same without the subtraction (demodulation only).
void BM_DemodulateOnly(benchmark::State& state) {
  const Fixture& d = Data();
  const RawDepthDecoder decode(d.decoding, d.z_per_path, kWidth, kHeight, nullptr);
  DemodulatedImage out;
  std::vector<std::uint8_t> measured;
  int f = 0;
  for (auto _ : state) {
    decode.Demodulate(d.raw[static_cast<std::size_t>(f)], &out, &measured);
    benchmark::DoNotOptimize(out.px.data());
    f = (f + 1) % kFrames;
  }
  MsPerFrame(state);
}
BENCHMARK(BM_DemodulateOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// Decoding a demodulated, subtracted frame: arg 0 the decoder alone (core's Decoder over every
// pixel), arg 1 with the device's bilateral and edge-aware filters (what the device runs).
void BM_Decode(benchmark::State& state) {
  const Fixture& d = Data();
  RawDecoding decoding = d.decoding;
  decoding.decoder.filters.bilateral = decoding.decoder.filters.edge = state.range(0) != 0;
  const RawDepthDecoder decode(decoding, d.z_per_path, kWidth, kHeight, &d.reference);
  std::vector<DemodulatedImage> demodulated(kFrames);
  std::vector<std::uint8_t> measured;
  for (int f = 0; f < kFrames; ++f)
    decode.Demodulate(d.raw[static_cast<std::size_t>(f)], &demodulated[static_cast<std::size_t>(f)],
                      &measured);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        decode.Decode(demodulated[static_cast<std::size_t>(f)], measured, 1000.0));
    f = (f + 1) % kFrames;
  }
  MsPerFrame(state);
}
BENCHMARK(BM_Decode)
    ->ArgName("filters")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The whole frame, raw samples to depth image, with the subtraction (arg 1) and without (0).
void BM_RawFrameToDepth(benchmark::State& state) {
  const Fixture& d = Data();
  const RawDepthDecoder decode(d.decoding, d.z_per_path, kWidth, kHeight,
                               state.range(0) ? &d.reference : nullptr);
  int f = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(decode(d.raw[static_cast<std::size_t>(f)], 1000.0));
    f = (f + 1) % kFrames;
  }
  MsPerFrame(state);
}
BENCHMARK(BM_RawFrameToDepth)
    ->ArgName("subtract")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace aquatof

BENCHMARK_MAIN();
