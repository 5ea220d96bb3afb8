#include "aquatof/core/rng.h"

#include <cmath>

namespace aquatof {

std::uint64_t RandomStream::Poisson(std::uint64_t i, double mean) const {
  if (!(mean > 0)) return 0;
  const RandomStream sub(Bits(i));
  if (mean > 1000.0) {
    const double x = std::round(mean + std::sqrt(mean) * sub.Normal(0));
    return x > 0 ? static_cast<std::uint64_t>(x) : 0;
  }
  // Inversion by sequential search (Devroye); the expected number of steps is mean + 1.
  const double u = sub.Uniform(0);
  double p = std::exp(-mean);
  double cdf = p;
  std::uint64_t k = 0;
  while (u > cdf && k < 100000) {
    ++k;
    p *= mean / static_cast<double>(k);
    cdf += p;
  }
  return k;
}

}  // namespace aquatof
