#include "core/transport/direction.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "tests/support/stats.h"

namespace weft {
namespace {

Vec3 UniformSphere(Rng& rng) {
  const double z = 1 - 2 * rng.Uniform();
  const double phi = kTwoPi * rng.Uniform();
  const double r = SafeSqrt(1 - z * z);
  return {r * std::cos(phi), r * std::sin(phi), z};
}

TEST(RotateDirection, KeepsUnitLengthAndPolarAngleEverywhere) {
  Rng rng(21);
  std::vector<Vec3> dirs = {{0, 0, 1}, {0, 0, -1}, {1e-17, 0, 1}, {0, -1e-300, -1},
                            {1, 0, 0}, {0, 1, 0}, Normalize(Vec3{1e-9, 1e-9, -1})};
  for (int i = 0; i < 20000; ++i) dirs.push_back(UniformSphere(rng));
  for (const Vec3& d : dirs) {
    const double mu = 2 * rng.Uniform() - 1;
    const CosSin phi = SampleAzimuth(rng);
    const Vec3 r = RotateDirection(d, mu, phi.c, phi.s);
    ASSERT_TRUE(IsFinite(r)) << d.ToString();
    EXPECT_NEAR(Length(r), 1.0, 1e-14) << d.ToString();
    EXPECT_NEAR(Dot(r, d), mu, 1e-13) << d.ToString() << " mu=" << mu;
  }
}

TEST(RotateDirection, ChainedRotationsStayUnit) {
  Rng rng(22);
  Vec3 d{0, 0, 1};
  for (int i = 0; i < 1000000; ++i) {
    const CosSin phi = SampleAzimuth(rng);
    d = RotateDirection(d, 2 * rng.Uniform() - 1, phi.c, phi.s);
  }
  EXPECT_NEAR(Dot(d, d), 1.0, 1e-14);
}

TEST(SampleAzimuth, IsOnTheCircleAndUniform) {
  Rng rng(23);
  const int n = 1000000, bins = 64;
  std::vector<double> obs(bins, 0), expd(bins, double(n) / bins);
  for (int i = 0; i < n; ++i) {
    const CosSin cs = SampleAzimuth(rng);
    ASSERT_NEAR(cs.c * cs.c + cs.s * cs.s, 1.0, 1e-14);
    double phi = std::atan2(cs.s, cs.c);
    if (phi < 0) phi += kTwoPi;
    obs[std::min(bins - 1, static_cast<int>(phi / kTwoPi * bins))] += 1;
  }
  const auto r = testing::Chi2Test(obs, expd);
  EXPECT_GT(r.p_value, 1e-4) << r.ToString();
}

TEST(RotateDirection, IsotropicScatteringFromAPoleGivesUniformSphere) {
  // mu uniform in [-1, 1] and a uniform azimuth around d = +z must fill the sphere uniformly:
  // chi-square on (cos, phi) cells of the result, measured in the world frame.
  Rng rng(24);
  const int n = 1000000, nz = 16, nphi = 16;
  std::vector<double> obs(nz * nphi, 0), expd(nz * nphi, double(n) / (nz * nphi));
  const Vec3 d = Normalize(Vec3{1e-12, 0, 1});
  for (int i = 0; i < n; ++i) {
    const CosSin cs = SampleAzimuth(rng);
    const Vec3 r = RotateDirection(d, 2 * rng.Uniform() - 1, cs.c, cs.s);
    double phi = std::atan2(r.y, r.x);
    if (phi < 0) phi += kTwoPi;
    const int iz = std::min(nz - 1, static_cast<int>((r.z + 1) / 2 * nz));
    const int ip = std::min(nphi - 1, static_cast<int>(phi / kTwoPi * nphi));
    obs[iz * nphi + ip] += 1;
  }
  const auto r = testing::Chi2Test(obs, expd);
  EXPECT_GT(r.p_value, 1e-4) << r.ToString();
}

// AzimuthFromBits against long double cos/sin of 2 pi (k + 1/2) / 2^32: the sector edges, the
// ends of the range and 1e6 random k. Its error budget (the table's rounding, the polynomials'
// rounding and the angle sum) is a few 1e-16; 1e-15 is the documented accuracy.
TEST(AzimuthFromBits, MatchesCosAndSinToOneEMinus15) {
  const auto& table = AzimuthTables();
  std::vector<uint32_t> ks = {0u, 1u, 0xffffffffu, 0x7fffffffu, 0x80000000u};
  for (uint32_t j = 0; j < 128; ++j) {  // each sector's ends and centre
    for (uint32_t off : {0u, 1u, (1u << 24) - 1u, 1u << 24, (1u << 25) - 1u}) {
      ks.push_back((j << 25) | off);
    }
  }
  Rng rng(25);
  for (int i = 0; i < 1000000; ++i) ks.push_back(static_cast<uint32_t>(rng.NextU64()));
  const long double two_pi = 6.283185307179586476925286766559005768L;
  double worst = 0;
  for (const uint32_t k : ks) {
    const CosSin cs = AzimuthFromBits(k, table);
    const long double phi = two_pi * (static_cast<long double>(k) + 0.5L) / 4294967296.0L;
    const double ec = std::fabs(static_cast<double>(cs.c - std::cos(phi)));
    const double es = std::fabs(static_cast<double>(cs.s - std::sin(phi)));
    worst = std::max({worst, ec, es});
    ASSERT_LT(ec, 1e-15) << "k=" << k;
    ASSERT_LT(es, 1e-15) << "k=" << k;
    ASSERT_NEAR(cs.c * cs.c + cs.s * cs.s, 1.0, 1e-15) << "k=" << k;
  }
  RecordProperty("worst_error", std::to_string(worst));
}

TEST(AzimuthFromBits, IsUniformAndKeepsChainedRotationsUnit) {
  const auto& table = AzimuthTables();
  Rng rng(26);
  const int n = 1000000, bins = 100;  // not a multiple of the 128 sectors
  std::vector<double> obs(bins, 0), expd(bins, double(n) / bins);
  Vec3 d{0, 0, 1};
  for (int i = 0; i < n; ++i) {
    const uint64_t bits = rng.NextU64();
    const CosSin cs = AzimuthFromBits(static_cast<uint32_t>(bits), table);
    double phi = std::atan2(cs.s, cs.c);
    if (phi < 0) phi += kTwoPi;
    obs[std::min(bins - 1, static_cast<int>(phi / kTwoPi * bins))] += 1;
    d = RotateDirection(d, 2 * (static_cast<double>(bits >> 32) * 0x1.0p-32) - 1, cs.c, cs.s);
  }
  const auto r = testing::Chi2Test(obs, expd);
  EXPECT_GT(r.p_value, 1e-4) << r.ToString();
  EXPECT_NEAR(Dot(d, d), 1.0, 1e-14);
}

}  // namespace
}  // namespace weft
