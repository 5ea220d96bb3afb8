// Reconstruction stages, ms per 512 x 424 frame on this machine, each measured against its
// peer in the same run where one exists. Timing never decides pass/fail (conventions.md 12).
//
//   build/bench/recon_bench [--benchmark_filter=Median]
//
// Every stage runs on all TBB threads (2 here) unless its name says otherwise.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aquatof/core/image_io.h"
#include "aquatof/core/rng.h"
#include "aquatof/recon/median_filter.h"

namespace aquatof {
namespace {

constexpr int kWidth = 512;
constexpr int kHeight = 424;

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// ---------------------------------------------------------------------------------------------
// Median filter (thesis section 3.3.4; issue 3, stage 2)
//
// Frames like the sensor's: a random tilted plane between about 600 and 900 mm, +-3 mm of noise,
// 20 % invalid zeros scattered over the frame. Eight frames are cycled, so that not every
// iteration reads the same, cache-hot input. Counters: ms_per_frame (wall clock, per frame).
//
// The peer is OpenCV's cv::medianBlur on the same CV_16U frames, which supports 16 bits only
// for ksize 3 and 5. It is a speed peer, not an equivalent: it does NOT ignore zeros (holes take
// part in the median and can win it) and replicates the border instead of clipping the window.
// OpenCV 4.6 runs it on one thread here (the same time with cv::setNumThreads(1) or 2), so the
// like-for-like ratio is BM_Median5x5OursOverOpenCv/one_thread:1.

constexpr int kMedianFrames = 8;

const std::vector<ImageU16>& MedianFrames() {
  static const std::vector<ImageU16> frames = [] {
    std::vector<ImageU16> out;
    for (int f = 0; f < kMedianFrames; ++f) {
      const RandomStream plane(2017, 0x3ed1a7, static_cast<std::uint64_t>(f));
      const RandomStream pixel(2017, 0x3ed1a8, static_cast<std::uint64_t>(f));
      const double centre_mm = 700.0 + 100.0 * plane.Uniform(0);   // 700-800
      const double du_mm = (plane.Uniform(1) - 0.5) * 2.0 * 0.19;  // <= +-49 mm across
      const double dv_mm = (plane.Uniform(2) - 0.5) * 2.0 * 0.23;  // <= +-49 mm down
      ImageU16 image;
      image.width = kWidth;
      image.height = kHeight;
      image.pixels.assign(static_cast<std::size_t>(kWidth) * kHeight, 0);
      for (int v = 0; v < kHeight; ++v)
        for (int u = 0; u < kWidth; ++u) {
          const auto i = static_cast<std::uint64_t>(v) * kWidth + static_cast<std::uint64_t>(u);
          if (pixel.Uniform(2 * i) < 0.2) continue;
          const double depth_mm = centre_mm + du_mm * (u - kWidth / 2) + dv_mm * (v - kHeight / 2) +
                                  6.0 * (pixel.Uniform(2 * i + 1) - 0.5);
          image.at(u, v) = static_cast<std::uint16_t>(depth_mm + 0.5);
        }
      out.push_back(std::move(image));
    }
    return out;
  }();
  return frames;
}

void SetMsPerFrame(benchmark::State& state, double seconds) {
  state.counters["ms_per_frame"] = 1e3 * seconds / static_cast<double>(state.iterations());
}

void RunMedian(benchmark::State& state, MedianFilterOptions::Method method) {
  MedianFilterOptions options;
  options.window = static_cast<int>(state.range(0));
  options.method = method;
  const std::vector<ImageU16>& frames = MedianFrames();
  std::size_t f = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    ImageU16 out = MedianFilter(frames[f++ % frames.size()], options);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  SetMsPerFrame(state, Seconds(std::chrono::steady_clock::now() - t0));
}

void BM_MedianHistogram(benchmark::State& state) {
  RunMedian(state, MedianFilterOptions::Method::kHistogram);
}
void BM_MedianSort(benchmark::State& state) {
  RunMedian(state, MedianFilterOptions::Method::kSort);
}

std::vector<cv::Mat> OpenCvFrames() {
  std::vector<cv::Mat> mats;
  for (const ImageU16& frame : MedianFrames())
    mats.push_back(
        cv::Mat(kHeight, kWidth, CV_16UC1, const_cast<std::uint16_t*>(frame.pixels.data()))
            .clone());
  return mats;
}

void BM_OpenCvMedianBlur16U(benchmark::State& state) {
  const int ksize = static_cast<int>(state.range(0));
  const std::vector<cv::Mat> frames = OpenCvFrames();
  cv::Mat out;
  std::size_t f = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    cv::medianBlur(frames[f++ % frames.size()], out, ksize);
    benchmark::DoNotOptimize(out.data);
  }
  SetMsPerFrame(state, Seconds(std::chrono::steady_clock::now() - t0));
  state.SetLabel("cv threads " + std::to_string(cv::getNumThreads()));
}

// The 5 x 5 ratio, ours over OpenCV, measured in one benchmark with the two calls interleaved
// on the same frame, so that load from elsewhere on the machine hits both alike. Counters:
// ours_ms, opencv_ms, ours_over_opencv (< 1: ours is faster); with state.range(0) == 1 ours runs
// on one TBB thread (OpenCV as it comes), the like-for-like figure if OpenCV's is serial.
void BM_Median5x5OursOverOpenCv(benchmark::State& state) {
  const bool one_thread = state.range(0) == 1;
  std::optional<tbb::global_control> control;
  if (one_thread) control.emplace(tbb::global_control::max_allowed_parallelism, 1);
  MedianFilterOptions options;
  options.window = 5;
  const std::vector<ImageU16>& frames = MedianFrames();
  const std::vector<cv::Mat> mats = OpenCvFrames();
  cv::Mat cv_out;
  double ours_s = 0, opencv_s = 0;
  std::size_t f = 0;
  for (auto _ : state) {
    const std::size_t k = f++ % frames.size();
    const auto t0 = std::chrono::steady_clock::now();
    ImageU16 out = MedianFilter(frames[k], options);
    benchmark::DoNotOptimize(out.pixels.data());
    const auto t1 = std::chrono::steady_clock::now();
    cv::medianBlur(mats[k], cv_out, 5);
    benchmark::DoNotOptimize(cv_out.data);
    const auto t2 = std::chrono::steady_clock::now();
    ours_s += Seconds(t1 - t0);
    opencv_s += Seconds(t2 - t1);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["ours_ms"] = 1e3 * ours_s / n;
  state.counters["opencv_ms"] = 1e3 * opencv_s / n;
  state.counters["ours_over_opencv"] = ours_s / opencv_s;
  state.SetLabel(one_thread ? "ours on 1 thread" : "ours on all threads");
}

BENCHMARK(BM_MedianHistogram)
    ->DenseRange(3, 15, 2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(0.5);
BENCHMARK(BM_MedianSort)
    ->Arg(5)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(0.5);
BENCHMARK(BM_OpenCvMedianBlur16U)
    ->Arg(3)
    ->Arg(5)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(0.5);
BENCHMARK(BM_Median5x5OursOverOpenCv)
    ->ArgName("one_thread")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace
}  // namespace aquatof

BENCHMARK_MAIN();
