#pragma once
// The renderer's random streams (conventions.md item 5). Each is addressed by counters only
// (the scene's seed, the stream, then frame, pixel and sample as the stream needs them), so a
// pixel's numbers depend neither on the thread that renders it nor on the order of the pixels,
// and two (frame, pixel, sample) addresses never share a stream (tests/sim/random_streams_test).
#include <cstdint>

#include "aquatof/core/rng.h"

namespace aquatof::render_streams {

inline constexpr std::uint64_t kSamplePattern = 1;
inline constexpr std::uint64_t kSensorNoise = 2;
inline constexpr std::uint64_t kParticles = 3;
inline constexpr std::uint64_t kInterreflection = 4;
inline constexpr std::uint64_t kMultipathNode = 5;
inline constexpr std::uint64_t kColourNoise = 6;
inline constexpr std::uint64_t kRegisteredColourNoise = 7;

// One counter per pixel (u < 65536).
constexpr std::uint64_t PixelKey(int u, int v) {
  return static_cast<std::uint64_t>(v) * 65536u + static_cast<std::uint64_t>(u);
}

// The sub-pixel sampling pattern of a pixel: the same in every frame.
inline RandomStream SamplePattern(std::uint64_t seed, std::uint64_t pixel_key) {
  return RandomStream(seed, kSamplePattern, pixel_key);
}

// The sensor noise of a pixel in a frame.
inline RandomStream SensorNoise(std::uint64_t seed, int frame, std::uint64_t pixel_key) {
  return RandomStream(seed, kSensorNoise, static_cast<std::uint64_t>(frame), pixel_key);
}

// The particles of a frame.
inline RandomStream Particles(std::uint64_t seed, int frame) {
  return RandomStream(seed, kParticles, static_cast<std::uint64_t>(frame));
}

// The multipath directions of sample `sample` of a pixel that no grid node shares a surface
// with: like the sampling pattern, the same in every frame (a fixed integration rule, not
// temporal noise).
inline RandomStream Interreflection(std::uint64_t seed, std::uint64_t pixel_key, int sample) {
  return RandomStream(seed, kInterreflection, pixel_key, static_cast<std::uint64_t>(sample));
}

// The multipath directions of grid node (i, j) (sim/src/multipath.h): the same in every frame.
inline RandomStream MultipathNode(std::uint64_t seed, int i, int j) {
  return RandomStream(seed, kMultipathNode, PixelKey(i, j));
}

// The colour camera's noise of a pixel in a frame (channel c at Normal(c)): the full-resolution
// image and the registered one (its own pixels, the IR camera's) have their own streams.
inline RandomStream ColourNoise(std::uint64_t seed, int frame, std::uint64_t pixel_key) {
  return RandomStream(seed, kColourNoise, static_cast<std::uint64_t>(frame), pixel_key);
}
inline RandomStream RegisteredColourNoise(std::uint64_t seed, int frame, std::uint64_t pixel_key) {
  return RandomStream(seed, kRegisteredColourNoise, static_cast<std::uint64_t>(frame), pixel_key);
}

}  // namespace aquatof::render_streams
