#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/base/status.h"
#include "core/base/vec3.h"
#include "tests/support/stats.h"

namespace weft {
namespace {

TEST(Rng, SameKeyGivesSameStreamAndDistinctKeysDiffer) {
  Rng a(42, 3, 7), b(42, 3, 7), c(42, 3, 8), d(42, 4, 7), e(43, 3, 7);
  std::set<uint64_t> firsts;
  for (int i = 0; i < 100; ++i) {
    const uint64_t va = a.NextU64();
    ASSERT_EQ(va, b.NextU64());
    if (i == 0) firsts = {va, c.NextU64(), d.NextU64(), e.NextU64()};
  }
  EXPECT_EQ(firsts.size(), 4u);
}

TEST(Rng, UniformIsInRangeAndPassesChiSquare) {
  Rng rng(1);
  const int kBins = 100, kN = 1000000;
  std::vector<double> obs(kBins, 0), exp(kBins, double(kN) / kBins);
  for (int i = 0; i < kN; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double v = rng.UniformOpenZero();
    ASSERT_GT(v, 0.0);
    ASSERT_LE(v, 1.0);
    obs[static_cast<int>(u * kBins)] += 1;
  }
  const auto r = testing::Chi2Test(obs, exp);
  EXPECT_GT(r.p_value, 1e-3) << r.ToString();
}

TEST(Stats, GammaQMatchesClosedForms) {
  // Q(1, x) = exp(-x); Q(1/2, x) = erfc(sqrt(x)).
  for (double x : {0.1, 1.0, 3.0, 20.0}) {
    EXPECT_NEAR(testing::GammaQ(1.0, x), std::exp(-x), 1e-13);
    EXPECT_NEAR(testing::GammaQ(0.5, x), std::erfc(std::sqrt(x)), 1e-13);
  }
}

TEST(Stats, Chi2RejectsAWrongDistribution) {
  Rng rng(5);
  const int kBins = 50, kN = 100000;
  std::vector<double> obs(kBins, 0), exp(kBins, double(kN) / kBins);
  for (int i = 0; i < kN; ++i) obs[static_cast<int>(std::sqrt(rng.Uniform()) * kBins)] += 1;
  EXPECT_LT(testing::Chi2Test(obs, exp).p_value, 1e-10);
}

TEST(Math, QuadraticIsStableWhenRootsDifferByManyOrders) {
  double t0, t1;
  // Roots 1e-9 and 1e9: the naive formula loses the small one entirely.
  ASSERT_TRUE(SolveQuadratic(1.0, -(1e9 + 1e-9), 1.0, &t0, &t1));
  EXPECT_NEAR(t0, 1e-9, 1e-24);
  EXPECT_NEAR(t1, 1e9, 1e-6);
  EXPECT_FALSE(SolveQuadratic(1.0, 0.0, 1.0, &t0, &t1));
}

TEST(Frame, FromNormalIsOrthonormalAndRoundTrips) {
  Rng rng(9);
  for (int i = 0; i < 1000; ++i) {
    const double z = 1 - 2 * rng.Uniform(), phi = kTwoPi * rng.Uniform();
    const double r = std::sqrt(1 - z * z);
    const Vec3 n{r * std::cos(phi), r * std::sin(phi), z};
    const Frame f = Frame::FromNormal(n);
    EXPECT_NEAR(Dot(f.s, f.t), 0, 1e-14);
    EXPECT_NEAR(Dot(f.s, f.n), 0, 1e-14);
    EXPECT_NEAR(Length(f.s), 1, 1e-14);
    EXPECT_NEAR(Dot(Cross(f.s, f.t), f.n), 1, 1e-14);  // right-handed
    const Vec3 v{0.3, -0.4, 0.5};
    const Vec3 back = f.ToLocal(f.FromLocal(v));
    EXPECT_NEAR(Length(back - v), 0, 1e-14);
  }
}

TEST(Status, NamesTheFieldAndCode) {
  const Status s = InvalidArgument("medium.radius_um", "must be > 0, got -1");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: medium.radius_um: must be > 0, got -1");
  StatusOr<int> v = 3;
  EXPECT_TRUE(v.ok());
  EXPECT_EQ(*v, 3);
  StatusOr<int> e = s;
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace weft
