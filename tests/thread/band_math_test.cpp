// The per-band kernels of core/thread/band_math.h: the vector exp against std::exp (ulps over the
// whole range, specials), every kernel against its scalar formula, independence of a band's result
// from its position in the array (tails), and the AVX2 and default clones giving the same bits.
#include "core/thread/band_math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>


namespace weft::thread {
namespace {

// Distance in units in the last place between two non-negative finite doubles (the bit patterns
// of non-negative doubles are ordered like their values, subnormals included).
int64_t UlpDistance(double a, double b) {
  int64_t ia, ib;
  std::memcpy(&ia, &a, 8);
  std::memcpy(&ib, &b, 8);
  return ia > ib ? ia - ib : ib - ia;
}

int64_t MaxUlp(const std::vector<double>& x) {
  std::vector<double> y(x.size());
  ExpArray(x.data(), y.data(), x.size());
  int64_t worst = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double ref = std::exp(x[i]);
    if (std::isinf(ref)) {
      EXPECT_EQ(y[i], ref) << "x=" << x[i];
      continue;
    }
    const int64_t d = UlpDistance(y[i], ref);
    EXPECT_LE(d, 2) << "x=" << x[i] << " exp=" << y[i] << " std::exp=" << ref;
    worst = std::max(worst, d);
  }
  return worst;
}

TEST(BandMath, ExpWithinTwoUlpOverTheWholeRange) {
  std::mt19937_64 gen(12345);
  std::vector<double> x;
  std::uniform_real_distribution<double> wide(-745.0, 709.7), used(-60.0, 20.0), small(-1.0, 1.0);
  for (int i = 0; i < 200000; ++i) x.push_back(wide(gen));
  for (int i = 0; i < 400000; ++i) x.push_back(used(gen));  // the weights' range in the walk
  for (int i = 0; i < 100000; ++i) x.push_back(small(gen));
  // Around the reduction's boundaries (odd multiples of ln2 / 2) and the ends of the range.
  for (int k = -2000; k <= 2000; ++k) {
    const double b = 0.5 * k * 0.69314718055994530942;
    if (b < -745.0 || b > 709.7) continue;
    x.push_back(b);
    x.push_back(std::nextafter(b, -1e300));
    x.push_back(std::nextafter(b, 1e300));
  }
  for (double v : {0.0, -0.0, 1e-300, -1e-300, 1e-17, -1e-17, 709.78, 709.782712893384, -708.39, -708.4,
                   -720.0, -740.0, -744.44, -745.13, 1.0, -1.0})
    x.push_back(v);
  const int64_t worst = MaxUlp(x);
  EXPECT_LE(worst, 2);
  std::printf("max ulp error of ExpArray against std::exp over %zu arguments: %lld\n", x.size(),
              static_cast<long long>(worst));
}

TEST(BandMath, ExpSpecialValues) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> x = {-inf, inf, std::nan(""), 710.0, 800.0, 1e300, -746.0, -1e300, 0.0};
  std::vector<double> y(x.size());
  ExpArray(x.data(), y.data(), x.size());
  EXPECT_EQ(y[0], 0.0);
  EXPECT_EQ(y[1], inf);
  EXPECT_TRUE(std::isnan(y[2]));
  EXPECT_EQ(y[3], inf);
  EXPECT_EQ(y[4], inf);
  EXPECT_EQ(y[5], inf);
  EXPECT_EQ(y[6], 0.0);
  EXPECT_EQ(y[7], 0.0);
  EXPECT_EQ(y[8], 1.0);
}

TEST(BandMath, ResultOfABandDoesNotDependOnItsPositionOrTheArrayLength) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-30.0, 5.0);
  std::vector<double> x(37);
  for (double& v : x) v = u(gen);
  std::vector<double> all(x.size());
  ExpArray(x.data(), all.data(), x.size());
  for (size_t n = 0; n <= x.size(); ++n) {
    std::vector<double> part(n + 1, -7.0);  // one guard element past the end
    ExpArray(x.data(), part.data(), n);
    for (size_t i = 0; i < n; ++i) ASSERT_EQ(part[i], all[i]) << n << " " << i;
    EXPECT_EQ(part[n], -7.0) << "wrote past the end, n=" << n;
  }
  for (size_t i = 0; i < x.size(); ++i) {
    double one;
    ExpArray(&x[i], &one, 1);
    EXPECT_EQ(one, all[i]);
  }
}

TEST(BandMath, KernelsMatchTheirScalarFormulas) {
  std::mt19937_64 gen(99);
  std::uniform_real_distribution<double> pos(0.01, 2.0), neg(-0.3, 0.1);
  for (size_t n : {1u, 2u, 3u, 4u, 5u, 8u, 33u}) {
    std::vector<double> r(n), c(n), f(n), a(n), q(n), alb(n), v0(n), v1(n);
    for (size_t i = 0; i < n; ++i) {
      r[i] = pos(gen), c[i] = neg(gen), f[i] = pos(gen), a[i] = pos(gen), q[i] = pos(gen) / 2;
      alb[i] = pos(gen) / 2, v0[i] = pos(gen), v1[i] = pos(gen);
    }
    const double s = 7.3, t = 0.37, inv_h = 1.0 / 1.7, scale = 0.83;
    auto near = [](double got, double want) { return std::abs(got - want) <= 4e-16 * std::abs(want) + 1e-300; };
    {  // MulExpSum
      std::vector<double> rr = r;
      const double sum = MulExpSum(rr.data(), c.data(), s, f.data(), n);
      double ref_sum = 0;
      for (size_t i = 0; i < n; ++i) {
        const double want = r[i] * (std::exp(c[i] * s) * f[i]);
        EXPECT_TRUE(near(rr[i], want)) << rr[i] << " vs " << want;
        ref_sum += rr[i];
      }
      EXPECT_NEAR(sum, ref_sum, 1e-15 * ref_sum);
    }
    {  // AddProducts
      std::vector<double> acc(n, 0.25);
      AddProducts(acc.data(), a.data(), q.data(), r.data(), scale, n);
      for (size_t i = 0; i < n; ++i) EXPECT_EQ(acc[i], 0.25 + a[i] * q[i] * r[i] * scale);
    }
    {  // CollisionUpdate
      std::vector<double> rr = r, aa = a;
      const SumMax sm = CollisionUpdate(rr.data(), aa.data(), alb.data(), v0.data(), v1.data(), t, inv_h, n);
      double ref_sum = 0, ref_max = 0;
      for (size_t i = 0; i < n; ++i) {
        EXPECT_EQ(rr[i], r[i] * ((v0[i] * (1 - t) + v1[i] * t) * inv_h));
        EXPECT_EQ(aa[i], a[i] * alb[i]);
        ref_sum += rr[i];
        ref_max = std::max(ref_max, aa[i] * rr[i]);
      }
      EXPECT_NEAR(sm.sum, ref_sum, 1e-15 * ref_sum);
      EXPECT_EQ(sm.max, ref_max);
    }
    {  // ForcedRatios + ExpWeights
      std::vector<double> rf(n), w(n);
      const SumMax sm = ForcedRatios(r.data(), a.data(), v0.data(), v1.data(), t, inv_h, rf.data(), n);
      double ref_sum = 0, ref_max = 0;
      for (size_t i = 0; i < n; ++i) {
        EXPECT_EQ(rf[i], r[i] * (v0[i] * (1 - t) + v1[i] * t) * inv_h);
        ref_sum += rf[i];
        ref_max = std::max(ref_max, a[i] * rf[i]);
      }
      EXPECT_NEAR(sm.sum, ref_sum, 1e-15 * ref_sum);
      EXPECT_EQ(sm.max, ref_max);
      ExpWeights(a.data(), rf.data(), c.data(), s, scale, w.data(), n);
      for (size_t i = 0; i < n; ++i) {
        EXPECT_TRUE(near(w[i], a[i] * rf[i] * std::exp(c[i] * s) * scale)) << i;
      }
    }
  }
}

TEST(BandMath, Avx2AndPortableKernelsGiveTheSameBits) {
  const BandKernels* avx2 = internal::Avx2BandKernels();
  if (avx2 == nullptr) GTEST_SKIP() << "no AVX2 on this CPU";
  const BandKernels& base = internal::PortableBandKernels();
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-745.0, 709.0), w(0.0, 2.0);
  const size_t n = 100003;
  std::vector<double> x(n), a(n), b(n), c(n), d(n), ya(n), yb(n), za(n), zb(n);
  for (size_t i = 0; i < n; ++i) x[i] = u(gen), a[i] = w(gen), b[i] = w(gen), c[i] = w(gen), d[i] = w(gen);
  auto same = [n](const std::vector<double>& p, const std::vector<double>& q) {
    return std::memcmp(p.data(), q.data(), n * sizeof(double)) == 0;
  };
  base.exp_array(x.data(), ya.data(), n);
  avx2->exp_array(x.data(), yb.data(), n);
  EXPECT_TRUE(same(ya, yb));
  for (size_t i = 0; i < n; ++i) x[i] *= 0.01;
  base.exp_weights(a.data(), b.data(), x.data(), 3.1, 0.7, ya.data(), n);
  avx2->exp_weights(a.data(), b.data(), x.data(), 3.1, 0.7, yb.data(), n);
  EXPECT_TRUE(same(ya, yb));
  ya = a, yb = a;
  EXPECT_EQ(base.mul_exp_sum(ya.data(), x.data(), 2.3, b.data(), n), avx2->mul_exp_sum(yb.data(), x.data(), 2.3, b.data(), n));
  EXPECT_TRUE(same(ya, yb));
  ya = a, yb = a;
  base.add_products(ya.data(), b.data(), c.data(), d.data(), 0.3, n);
  avx2->add_products(yb.data(), b.data(), c.data(), d.data(), 0.3, n);
  EXPECT_TRUE(same(ya, yb));
  ya = a, yb = a, za = b, zb = b;
  const SumMax s1 = base.collision_update(ya.data(), za.data(), c.data(), d.data(), x.data(), 0.3, 1.7, n);
  const SumMax s2 = avx2->collision_update(yb.data(), zb.data(), c.data(), d.data(), x.data(), 0.3, 1.7, n);
  EXPECT_EQ(s1.sum, s2.sum);
  EXPECT_EQ(s1.max, s2.max);
  EXPECT_TRUE(same(ya, yb));
  EXPECT_TRUE(same(za, zb));
  const SumMax f1 = base.forced_ratios(a.data(), b.data(), c.data(), d.data(), 0.6, 0.9, ya.data(), n);
  const SumMax f2 = avx2->forced_ratios(a.data(), b.data(), c.data(), d.data(), 0.6, 0.9, yb.data(), n);
  EXPECT_EQ(f1.sum, f2.sum);
  EXPECT_EQ(f1.max, f2.max);
  EXPECT_TRUE(same(ya, yb));
  // The forced-exit bound (an n x n matrix of ratio bounds: every band count up to 37, so every
  // tail length).
  for (size_t m = 1; m <= 37; ++m) {
    const size_t gs = 1 + m % 5;
    std::vector<double> grp(((m + gs - 1) / gs) * m);
    for (double& v : grp) v = 0.5 * w(gen);
    std::vector<double> own(m);
    for (size_t i = 0; i < m; ++i) own[i] = grp[(i / gs) * m + i];
    EXPECT_EQ(base.forced_ratio_bound(a.data(), b.data(), grp.data(), own.data(), gs, m),
              avx2->forced_ratio_bound(a.data(), b.data(), grp.data(), own.data(), gs, m))
        << m;
  }
}

}  // namespace
}  // namespace weft::thread
