// The renderer's random streams (sim/src/random_streams.h). Oracle: counter-based randomness
// (conventions.md item 5) needs a distinct stream for every address it is drawn at; the key of a
// stream is a 64-bit hash, so distinct addresses collide with probability ~n^2 / 2^65 (nil for
// the thousands checked here), while two addresses folded into one counter collide exactly.
#include "../../sim/src/random_streams.h"

#include <gtest/gtest.h>

#include <set>

namespace aquatof {
namespace {

constexpr std::uint64_t kSeed = 7;
constexpr int kMaxSamplesPerPixel = 1024;  // scenes/README.md, render.samples_per_pixel

TEST(RandomStreams, EverySampleOfNeighbouringPixelsHasItsOwnInterreflectionStream) {
  // A 3 x 3 block of pixels at the maximum sample count: each (pixel, sample) its own key,
  // also across the pixel-key's row boundary (u = 65535 next to u = 0 of the next row).
  std::set<std::uint64_t> keys;
  std::size_t n = 0;
  for (const auto& [u0, v0] : {std::pair{100, 200}, std::pair{65534, 5}})
    for (int v = v0; v < v0 + 3; ++v)
      for (int u = u0; u < u0 + 3; ++u)
        for (int i = 0; i < kMaxSamplesPerPixel; ++i, ++n)
          keys.insert(
              render_streams::Interreflection(kSeed, render_streams::PixelKey(u, v), i).key());
  EXPECT_EQ(keys.size(), n);
}

TEST(RandomStreams, TheInterreflectionStreamIsFixedPerPixelAndSample) {
  // The same address, the same numbers (no hidden state); another seed, other numbers.
  const std::uint64_t pixel = render_streams::PixelKey(10, 20);
  EXPECT_EQ(render_streams::Interreflection(kSeed, pixel, 3).Bits(0),
            render_streams::Interreflection(kSeed, pixel, 3).Bits(0));
  EXPECT_NE(render_streams::Interreflection(kSeed, pixel, 3).Bits(0),
            render_streams::Interreflection(kSeed + 1, pixel, 3).Bits(0));
}

TEST(RandomStreams, PixelFrameAndStreamAddressesAreDistinct) {
  std::set<std::uint64_t> keys;
  std::size_t n = 0;
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 3; ++u) {
      const std::uint64_t pixel = render_streams::PixelKey(u, v);
      keys.insert(render_streams::SamplePattern(kSeed, pixel).key());
      ++n;
      for (int frame = 0; frame < 4; ++frame, ++n)
        keys.insert(render_streams::SensorNoise(kSeed, frame, pixel).key());
      for (int i = 0; i < 4; ++i, ++n)
        keys.insert(render_streams::Interreflection(kSeed, pixel, i).key());
    }
  for (int frame = 0; frame < 4; ++frame, ++n)
    keys.insert(render_streams::Particles(kSeed, frame).key());
  EXPECT_EQ(keys.size(), n);
}

}  // namespace
}  // namespace aquatof
