#include "core/transport/exponential.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/stats.h"

namespace weft {
namespace {

TEST(Ziggurat, BaseEdgeMatchesMarsagliaTsang) {
  // Marsaglia & Tsang 2000, J. Stat. Softw. 5(8), the 256-layer exponential:
  // r = 7.69711747013104972.
  EXPECT_NEAR(ziggurat_internal::GetTables().r, 7.69711747013104972, 1e-12);
}

TEST(Ziggurat, MomentsMatchUnitExponential) {
  Rng rng(11);
  const int n = 2000000;
  double s = 0, s2 = 0, s3 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = SampleExponential(rng);
    ASSERT_GE(x, 0.0);
    s += x;
    s2 += x * x;
    s3 += x * x * x;
  }
  // E[x] = 1, Var = 1, E[x^3] = 6. Standard errors: sqrt(Var/n), sqrt(Var(x^2)/n) with
  // Var(x^2) = 24 - 4 = 20, Var(x^3) = 720 - 36 = 684. 4 sigma.
  EXPECT_NEAR(s / n, 1.0, 4 * std::sqrt(1.0 / n));
  EXPECT_NEAR(s2 / n, 2.0, 4 * std::sqrt(20.0 / n));
  EXPECT_NEAR(s3 / n, 6.0, 4 * std::sqrt(684.0 / n));
}

TEST(Ziggurat, HistogramPassesChiSquareAgainstCdf) {
  // 200 bins of width 0.05 on [0, 10), plus the tail, against 1e6 * (e^{-a} - e^{-b}).
  Rng rng(12);
  const int n = 1000000, bins = 200;
  const double width = 0.05;
  std::vector<double> obs(bins + 1, 0), expd(bins + 1, 0);
  for (int i = 0; i < n; ++i) {
    const double x = SampleExponential(rng);
    const int b = x < bins * width ? static_cast<int>(x / width) : bins;
    obs[b] += 1;
  }
  for (int b = 0; b < bins; ++b) expd[b] = n * (std::exp(-b * width) - std::exp(-(b + 1) * width));
  expd[bins] = n * std::exp(-bins * width);
  const auto r = testing::Chi2Test(obs, expd);
  EXPECT_GT(r.p_value, 1e-4) << r.ToString();
}

TEST(Ziggurat, TailBeyondBaseLayerHasTheRightMass) {
  // P(x > r) = e^{-r} = 4.5e-4: with 4e6 draws, ~1820 expected; Poisson 4 sigma.
  Rng rng(13);
  const int n = 4000000;
  const double r = ziggurat_internal::GetTables().r;
  int tail = 0;
  double tail_excess = 0;
  for (int i = 0; i < n; ++i) {
    const double x = SampleExponential(rng);
    if (x > r) {
      ++tail;
      tail_excess += x - r;
    }
  }
  const double expected = n * std::exp(-r);
  EXPECT_NEAR(tail, expected, 4 * std::sqrt(expected));
  // Memorylessness: the excess over r is Exp(1), mean 1, standard error 1/sqrt(tail).
  EXPECT_NEAR(tail_excess / tail, 1.0, 4 / std::sqrt(double(tail)));
}

TEST(Ziggurat, AgreesWithInversionInDistribution) {
  // Two-sample comparison of the quantiles P(x < q) for q = 0.1, 1, 3 (binomial 4 sigma).
  Rng a(14), b(15);
  const int n = 1000000;
  for (double q : {0.1, 1.0, 3.0}) {
    int ca = 0, cb = 0;
    for (int i = 0; i < n; ++i) {
      ca += SampleExponential(a) < q;
      cb += SampleExponentialLog(b) < q;
    }
    const double p = 1 - std::exp(-q), se = std::sqrt(p * (1 - p) / n);
    EXPECT_NEAR(double(ca) / n, p, 4 * se) << "q=" << q;
    EXPECT_NEAR(double(cb) / n, p, 4 * se) << "q=" << q;
  }
}

}  // namespace
}  // namespace weft
