#include "core/transport/direction.h"

#include <cmath>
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

}  // namespace
}  // namespace weft
