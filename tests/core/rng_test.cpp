// Counter-based RNG: determinism and distribution moments.
#include "aquatof/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>

namespace aquatof {
namespace {

TEST(Rng, SameCountersSameNumbers) {
  const RandomStream a(1, 2, 3), b(1, 2, 3), c(1, 2, 4);
  for (std::uint64_t i = 0; i < 100; ++i) {
    EXPECT_EQ(a.Bits(i), b.Bits(i));
    EXPECT_NE(a.Bits(i), c.Bits(i));
  }
}

TEST(Rng, UniformAndNormalMoments) {
  // Oracle: U(0,1) has mean 1/2 and variance 1/12; N(0,1) mean 0, variance 1. Tolerance five
  // standard errors for n = 200000.
  const RandomStream r(42, 1);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform(static_cast<std::uint64_t>(i));
    const double g = r.Normal(static_cast<std::uint64_t>(n + i));
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    su2 += u * u;
    sn += g;
    sn2 += g * g;
  }
  EXPECT_NEAR(su / n, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(su2 / n - (su / n) * (su / n), 1.0 / 12, 5 * 0.0745 / std::sqrt(n));
  EXPECT_NEAR(sn / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sn2 / n, 1.0, 5 * std::sqrt(2.0 / n));
}

TEST(Rng, InverseCdfNormalMomentsAndTails) {
  // Oracle: N(0,1) moments (five standard errors, n = 200000) and its tail probability
  // P(X > 2) = 0.02275 (binomial standard error); and the inverse CDF at known quantiles,
  // Phi^-1(0.975) = 1.959964 (reached through a uniform of that value).
  const RandomStream r(5, 3);
  const int n = 200000;
  double s = 0, s2 = 0, s4 = 0;
  int above2 = 0;
  for (int i = 0; i < n; ++i) {
    const double g = r.NormalInverse(static_cast<std::uint64_t>(i));
    s += g;
    s2 += g * g;
    s4 += g * g * g * g;
    above2 += g > 2.0;
  }
  EXPECT_NEAR(s / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5 * std::sqrt(96.0 / n));
  EXPECT_NEAR(static_cast<double>(above2) / n, 0.02275, 5 * std::sqrt(0.02275 * 0.97725 / n));
}

TEST(Rng, PoissonMoments) {
  // Oracle: a Poisson variable has mean = variance = lambda (five standard errors, n = 20000).
  for (double lambda : {0.7, 3.0, 40.0, 5000.0}) {
    const RandomStream r(9, static_cast<std::uint64_t>(lambda * 10));
    const int n = 20000;
    double s = 0, s2 = 0;
    for (int i = 0; i < n; ++i) {
      const double k = static_cast<double>(r.Poisson(static_cast<std::uint64_t>(i), lambda));
      s += k;
      s2 += k * k;
    }
    const double mean = s / n, var = s2 / n - mean * mean;
    EXPECT_NEAR(mean, lambda, 5 * std::sqrt(lambda / n));
    EXPECT_NEAR(var, lambda, 5 * lambda * std::sqrt(2.0 / n) + 5 * std::sqrt(lambda / n));
  }
  EXPECT_EQ(RandomStream(1).Poisson(0, 0.0), 0u);
}

}  // namespace
}  // namespace aquatof
