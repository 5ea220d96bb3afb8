// Median filter on 16-bit depth with invalid zeros.
// Oracles: for kSort, medians computed by hand on tiny images; for kHistogram, kSort itself,
// bit for bit; for the salt-and-pepper test, the closed form "outliers fewer than half the
// window leave the plane value"; for thread independence, the single-thread result.
#include "aquatof/recon/median_filter.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "aquatof/core/rng.h"
#include "common/test_util.h"

namespace aquatof {
namespace {

using Method = MedianFilterOptions::Method;

ImageU16 MakeImage(int width, int height, std::vector<std::uint16_t> pixels) {
  ImageU16 image;
  image.width = width;
  image.height = height;
  image.pixels = std::move(pixels);
  return image;
}

ImageU16 Filled(int width, int height, std::uint16_t value) {
  return MakeImage(width, height,
                   std::vector<std::uint16_t>(static_cast<std::size_t>(width) * height, value));
}

// A zero with probability zero_fraction, else uniform in [lo, hi]; counter-based, so the same
// seed gives the same image.
ImageU16 RandomImage(int width, int height, double zero_fraction, int lo, int hi,
                     std::uint64_t seed) {
  const RandomStream rng(seed, 0x3ed1a7);
  ImageU16 image = Filled(width, height, 0);
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    if (rng.Uniform(2 * i) < zero_fraction) continue;
    const auto span = static_cast<std::uint64_t>(hi - lo + 1);
    image.pixels[i] = static_cast<std::uint16_t>(lo + static_cast<int>(rng.Bits(2 * i + 1) % span));
  }
  return image;
}

ImageU16 Filter(const ImageU16& image, int window, Method method) {
  MedianFilterOptions options;
  options.window = window;
  options.method = method;
  return MedianFilter(image, options);
}

// Index of the first differing pixel as "(u, v): a vs b", or "" if identical.
std::string FirstDifference(const ImageU16& a, const ImageU16& b) {
  if (a.width != b.width || a.height != b.height) return "size differs";
  for (int v = 0; v < a.height; ++v)
    for (int u = 0; u < a.width; ++u)
      if (a.at(u, v) != b.at(u, v))
        return "(" + std::to_string(u) + ", " + std::to_string(v) +
               "): " + std::to_string(a.at(u, v)) + " vs " + std::to_string(b.at(u, v));
  return "";
}

const Method kMethods[] = {Method::kSort, Method::kHistogram};

// Oracle: hand computation. Window 3 on a 4 x 3 image with holes: all windows but those of the
// two middle pixels are clipped at the border, and several hold an even number of valid values,
// which gives the lower median.
TEST(MedianFilter, TinyImageWithHolesMatchesHandComputation) {
  const ImageU16 image = MakeImage(4, 3,
                                   {10, 0, 30, 40,  //
                                    0, 50, 60, 0,   //
                                    70, 80, 0, 90});
  // (0,0): {10,50} -> 10; (2,0): {30,40,50,60} -> 40; (3,0): {30,40,60} -> 40;
  // (1,1): {10,30,50,60,70,80} -> 50; (2,1): {30,40,50,60,80,90} -> 50;
  // (0,2): {50,70,80} -> 70; (1,2): {50,60,70,80} -> 60; (3,2): {60,90} -> 60; zeros stay 0.
  const std::vector<std::uint16_t> expected = {10, 0,  40, 40,  //
                                               0,  50, 50, 0,   //
                                               70, 60, 0,  60};
  for (Method method : kMethods) EXPECT_EQ(Filter(image, 3, method).pixels, expected);
}

// Oracle: hand computation, with values on both sides of the coarse-bin boundaries 256 and
// 65280 and the extremes 1 and 65535.
TEST(MedianFilter, ValuesAcrossHighByteBoundaries) {
  const ImageU16 image = MakeImage(5, 1, {65535, 256, 255, 1, 65280});
  // (0): {65535,256} -> 256; (1): {65535,256,255} -> 256; (2): {256,255,1} -> 255;
  // (3): {255,1,65280} -> 255; (4): {1,65280} -> 1.
  const std::vector<std::uint16_t> expected = {256, 256, 255, 255, 1};
  for (Method method : kMethods) EXPECT_EQ(Filter(image, 3, method).pixels, expected);
}

// Oracle: hand computation. An even count of valid values gives the lower median, the
// (k - 1) / 2-th smallest.
TEST(MedianFilter, EvenCountGivesLowerMedian) {
  for (Method method : kMethods) {
    // Two values in different coarse bins: both pixels see {300, 5000}.
    EXPECT_EQ(Filter(MakeImage(2, 1, {5000, 300}), 3, method).pixels,
              (std::vector<std::uint16_t>{300, 300}));
    // Four values: every pixel sees all of {1000, 2000, 3000, 4000}: lower median 2000.
    EXPECT_EQ(Filter(MakeImage(2, 2, {1000, 4000, 3000, 2000}), 5, method).pixels,
              (std::vector<std::uint16_t>(4, 2000)));
  }
}

// Oracle: hand computation on a ramp, value 1 + u + 6 v: a window clipped at the border holds
// only the pixels inside the image (no replication, no reflection).
TEST(MedianFilter, WindowsAreClippedAtTheBorder) {
  std::vector<std::uint16_t> ramp;
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 6; ++u) ramp.push_back(static_cast<std::uint16_t>(1 + u + 6 * v));
  const ImageU16 image = MakeImage(6, 6, ramp);
  for (Method method : kMethods) {
    const ImageU16 out = Filter(image, 5, method);
    EXPECT_EQ(out.at(0, 0), 8);   // {1,2,3,7,8,9,13,14,15}
    EXPECT_EQ(out.at(5, 5), 29);  // {22,23,24,28,29,30,34,35,36}
    EXPECT_EQ(out.at(0, 5), 26);  // {19,20,21,25,26,27,31,32,33}
    EXPECT_EQ(out.at(2, 0), 9);   // 15 values {1..5, 7..11, 13..17}: the 8th smallest
    EXPECT_EQ(out.at(1, 0), 8);   // 12 values {1..4, 7..10, 13..16}: the 6th smallest
    EXPECT_EQ(out.at(2, 2), 15);  // a full window on a ramp: the centre value
  }
}

// Oracle: the definition (no valid value in any window gives 0 everywhere).
TEST(MedianFilter, AllZerosStayZero) {
  const ImageU16 image = Filled(512, 424, 0);
  for (Method method : kMethods)
    for (int window : {3, 15}) EXPECT_EQ(Filter(image, window, method).pixels, image.pixels);
}

// Oracle: the definition (a lone valid pixel is the only value of its window; every zero stays
// zero), at an interior pixel, a corner and an edge.
TEST(MedianFilter, SingleValidPixelIsKept) {
  for (const auto& [u, v] : {std::pair{200, 150}, std::pair{0, 0}, std::pair{511, 423},
                             std::pair{511, 31}, std::pair{17, 32}}) {
    ImageU16 image = Filled(512, 424, 0);
    image.at(u, v) = 1234;
    for (Method method : kMethods)
      for (int window : {3, 9, 15}) {
        const ImageU16 out = Filter(image, window, method);
        EXPECT_EQ(out.pixels, image.pixels) << "pixel " << u << "," << v << " window " << window;
      }
  }
}

// Oracle: kSort, bit for bit, on full-size random frames with 30 % zeros and every window. The
// value ranges exercise the histogram's paths: the full 16-bit range (medians in a different
// coarse bin at almost every pixel), a scene-like 600-900 mm (the fine kernel histogram caught
// up column by column) and 1-300 (across the first coarse boundary).
TEST(MedianFilter, HistogramEqualsSortOnRandomFramesForEveryWindow) {
  const int ranges[][2] = {{1, 65535}, {600, 900}, {1, 300}};
  std::uint64_t seed = 1;
  for (const auto& range : ranges) {
    const ImageU16 image = RandomImage(512, 424, 0.3, range[0], range[1], seed++);
    for (int window = 3; window <= 15; window += 2) {
      const std::string diff = FirstDifference(Filter(image, window, Method::kHistogram),
                                               Filter(image, window, Method::kSort));
      EXPECT_EQ(diff, "") << "values " << range[0] << "-" << range[1] << ", window " << window;
    }
  }
}

// Oracle: kSort, bit for bit, on image sizes that stress the borders: narrower or shorter than
// the window, one pixel wide or high, heights that are not a multiple of the strip height.
TEST(MedianFilter, HistogramEqualsSortOnSmallAndOddSizes) {
  const int sizes[][2] = {{1, 1}, {1, 37}, {37, 1}, {5, 3}, {14, 14}, {16, 70}, {33, 65}, {97, 33}};
  std::uint64_t seed = 100;
  for (const auto& size : sizes)
    for (double zeros : {0.0, 0.3, 0.9}) {
      const ImageU16 image = RandomImage(size[0], size[1], zeros, 1, 2000, seed++);
      for (int window = 3; window <= 15; window += 2) {
        const std::string diff = FirstDifference(Filter(image, window, Method::kHistogram),
                                                 Filter(image, window, Method::kSort));
        EXPECT_EQ(diff, "") << size[0] << " x " << size[1] << ", zeros " << zeros << ", window "
                            << window;
      }
    }
}

// Oracle: kSort, bit for bit: a band of rows without any valid value (whole strips of the
// histogram method skip their work) and values far up the 16-bit range (coarse bins that do not
// start at 0), after frames of other sizes and ranges (the per-thread scratch memory is reused).
TEST(MedianFilter, HistogramEqualsSortAcrossEmptyBandsAndHighValues) {
  ImageU16 image = RandomImage(512, 424, 0.3, 40000, 40600, 77);
  for (int v = 40; v < 130; ++v)
    for (int u = 0; u < image.width; ++u) image.at(u, v) = 0;
  for (int window : {3, 9, 15}) {
    Filter(RandomImage(37, 50, 0.1, 1, 65535, 78), window, Method::kHistogram);
    EXPECT_EQ(FirstDifference(Filter(image, window, Method::kHistogram),
                              Filter(image, window, Method::kSort)),
              "")
        << "window " << window;
  }
}

// Oracle: closed form. A plane of 1000 mm with 5 % outliers (salt: up to 65535, pepper: down
// to 1) and 5 % holes: where the plane values outnumber the outliers in a window (checked for
// every window, even those clipped to 3 x 3 at a corner), the median is the plane value, so
// every valid pixel comes out 1000 and every hole stays 0.
TEST(MedianFilter, RemovesSaltAndPepperFromAPlane) {
  const RandomStream rng(7, 0x5a17);
  ImageU16 image = Filled(512, 424, 1000);
  int outliers = 0;
  for (std::size_t i = 0; i < image.pixels.size(); ++i) {
    const double r = rng.Uniform(2 * i);
    if (r < 0.05) {
      image.pixels[i] = 0;
    } else if (r < 0.10) {
      const double x = rng.Uniform(2 * i + 1);
      image.pixels[i] =
          static_cast<std::uint16_t>(x < 0.5 ? 1 + 998 * 2 * x : 1001 + 64534 * (2 * x - 1));
      ++outliers;
    }
  }
  ASSERT_GT(outliers, 10000);
  // The precondition of the closed form, checked rather than hoped for: in every window of a
  // valid pixel the plane values outnumber the outliers.
  for (int v = 0; v < image.height; ++v)
    for (int u = 0; u < image.width; ++u) {
      if (image.at(u, v) == 0) continue;
      int plane = 0, other = 0;
      for (int y = std::max(0, v - 2); y <= std::min(image.height - 1, v + 2); ++y)
        for (int x = std::max(0, u - 2); x <= std::min(image.width - 1, u + 2); ++x) {
          const std::uint16_t d = image.at(x, y);
          plane += d == 1000;
          other += d != 1000 && d != 0;
        }
      ASSERT_GT(plane, other) << u << "," << v;
    }
  for (Method method : kMethods) {
    const ImageU16 out = Filter(image, 5, method);
    int wrong = 0;
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
      wrong += out.pixels[i] != (image.pixels[i] == 0 ? 0 : 1000);
    EXPECT_EQ(wrong, 0);
  }
}

// Oracle: the allowed range in MedianFilterOptions (odd, 3 to 15); the message names the key.
TEST(MedianFilter, CheckRejectsBadWindows) {
  for (int window : {4, 1, 17, 0, -3, 16}) {
    MedianFilterOptions options;
    options.window = window;
    const std::string message = testing::ErrorOf([&] { options.Check(); });
    EXPECT_NE(message.find("median.window"), std::string::npos) << message;
    EXPECT_NE(message.find("[3, 15]"), std::string::npos) << message;
    EXPECT_NE(message.find(std::to_string(window)), std::string::npos) << message;
    EXPECT_NE(testing::ErrorOf([&] { MedianFilter(Filled(8, 8, 1), options); }), "no error");
  }
  for (int window = 3; window <= 15; window += 2) {
    MedianFilterOptions options;
    options.window = window;
    EXPECT_NO_THROW(options.Check());
  }
}

// Oracle: the definition of ImageU16 (width * height pixels).
TEST(MedianFilter, RejectsInconsistentImage) {
  ImageU16 image = Filled(8, 8, 1);
  image.pixels.pop_back();
  EXPECT_NE(testing::ErrorOf([&] { MedianFilter(image, MedianFilterOptions{}); }).find("median"),
            std::string::npos);
}

// Oracle: the single-thread result (and kSort); the strip partition is fixed, so any thread
// count gives the same image.
TEST(MedianFilter, ResultIsIndependentOfThreadCount) {
  const ImageU16 image = RandomImage(512, 424, 0.2, 600, 900, 42);
  for (int window : {5, 15}) {
    ImageU16 one, two;
    {
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, 1);
      one = Filter(image, window, Method::kHistogram);
    }
    {
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, 2);
      two = Filter(image, window, Method::kHistogram);
    }
    EXPECT_EQ(FirstDifference(one, two), "") << "window " << window;
    EXPECT_EQ(FirstDifference(one, Filter(image, window, Method::kSort)), "");
  }
}

}  // namespace
}  // namespace aquatof
