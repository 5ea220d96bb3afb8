#pragma once
// Counter-based randomness (conventions.md section 5): every random number is a pure function
// of (seed, stream, index...), so results never depend on thread count or scheduling.
// There is no global or stateful generator anywhere in aquatof.
#include <cmath>
#include <cstdint>

namespace aquatof {

// A 64-bit finaliser with good avalanche (the splitmix64 / Stafford "mix13" constants).
constexpr std::uint64_t Mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

// Hash of a sequence of counters; order matters.
constexpr std::uint64_t HashCounters(std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
                                     std::uint64_t d = 0, std::uint64_t e = 0) {
  std::uint64_t h = Mix64(a + 0x9e3779b97f4a7c15ULL);
  h = Mix64(h ^ (b + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)));
  h = Mix64(h ^ (c + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)));
  h = Mix64(h ^ (d + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)));
  h = Mix64(h ^ (e + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2)));
  return h;
}

// Uniform double in [0, 1) from the top 53 bits of a hash.
constexpr double UniformFromHash(std::uint64_t h) {
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// A stream of random numbers addressed by a key; Uniform(i) is the i-th number of the stream.
// Copyable, stateless: the same key and index always give the same number.
class RandomStream {
 public:
  constexpr explicit RandomStream(std::uint64_t key) : key_(key) {}
  RandomStream(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0,
               std::uint64_t d = 0)
      : key_(HashCounters(seed, a, b, c, d)) {}

  constexpr std::uint64_t Bits(std::uint64_t i) const { return Mix64(key_ ^ Mix64(i + 1)); }
  constexpr double Uniform(std::uint64_t i) const { return UniformFromHash(Bits(i)); }
  // Standard normal from two uniforms (Box-Muller); uses indices 2i and 2i+1.
  double Normal(std::uint64_t i) const {
    const double u1 = 1.0 - Uniform(2 * i);  // (0, 1]
    const double u2 = Uniform(2 * i + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // Standard normal by inversion of the normal CDF at uniform i (Acklam's rational
  // approximation, relative error < 1.2e-9; a logarithm only in the outer 5 % of the tails).
  double NormalInverse(std::uint64_t i) const;
  // Two independent standard normals from uniforms 2i and 2i+1 (both Box-Muller outputs).
  void NormalPair(std::uint64_t i, double* a, double* b) const {
    const double r = std::sqrt(-2.0 * std::log(1.0 - Uniform(2 * i)));
    const double angle = 6.283185307179586 * Uniform(2 * i + 1);
    *a = r * std::cos(angle);
    *b = r * std::sin(angle);
  }
  // Poisson-distributed count with the given mean. Inversion for small means, a normal
  // approximation rounded to an integer for large means (mean > 1e3).
  std::uint64_t Poisson(std::uint64_t i, double mean) const;

  std::uint64_t key() const { return key_; }

 private:
  std::uint64_t key_;
};

}  // namespace aquatof
