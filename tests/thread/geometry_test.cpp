// Unit tests of the thread engine's building blocks: the common spectral phase table and the
// ray-cylinder geometry.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/medium/phase.h"
#include "core/thread/cylinder.h"
#include "core/thread/spectral_phase.h"
#include "tests/support/stats.h"

namespace weft::thread {
namespace {

TEST(SpectralPhaseTable, NormalisedAndMeanCosineOfHg) {
  std::vector<std::shared_ptr<const PhaseFunction>> p = {
      std::make_shared<HenyeyGreensteinPhase>(0.9), std::make_shared<HenyeyGreensteinPhase>(-0.3),
      std::make_shared<IsotropicPhase>()};
  auto t = SpectralPhaseTable::Build(p);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_FALSE(t->identical());
  for (size_t b = 0; b < 3; ++b) {
    // 2 pi integral over mu by a fine midpoint rule on top of the interpolant.
    double acc = 0;
    const int n = 400000;
    for (int i = 0; i < n; ++i) acc += t->Eval(b, -1 + (i + 0.5) * 2.0 / n) * 2.0 / n;
    EXPECT_NEAR(kTwoPi * acc, 1.0, 1e-6) << "band " << b;
    // Re-tabulation error of g: piecewise-linear on 2048 uniform-theta intervals.
    EXPECT_NEAR(t->MeanCosine(b), p[b]->MeanCosine(), 2e-4) << "band " << b;
  }
  double out[3];
  for (double mu : {-1.0, -0.5, 0.0, 0.3, 0.99, 1.0}) {
    t->EvalAll(mu, out);
    for (size_t b = 0; b < 3; ++b) EXPECT_DOUBLE_EQ(out[b], t->Eval(b, mu));
  }
}

TEST(SpectralPhaseTable, SamplingMatchesDensityChi2) {
  std::vector<std::shared_ptr<const PhaseFunction>> p = {std::make_shared<HenyeyGreensteinPhase>(0.7),
                                                         std::make_shared<HenyeyGreensteinPhase>(0.2)};
  auto t = SpectralPhaseTable::Build(p);
  ASSERT_TRUE(t.ok());
  const int cells = 64, n = 500000;
  for (size_t b = 0; b < 2; ++b) {
    std::vector<double> obs(cells, 0), expct(cells, 0);
    Rng rng(7, b, 0);
    for (int i = 0; i < n; ++i) {
      const double mu = t->Sample(b, rng.Uniform());
      ASSERT_TRUE(mu >= -1 && mu <= 1);
      obs[std::min(cells - 1, static_cast<int>((mu + 1) / 2 * cells))] += 1;
    }
    for (int c = 0; c < cells; ++c) {
      const int sub = 2000;
      double acc = 0;
      for (int s = 0; s < sub; ++s) acc += t->Eval(b, -1 + (c + (s + 0.5) / sub) * 2.0 / cells);
      expct[c] = kTwoPi * acc / sub * (2.0 / cells) * n;
    }
    const auto r = weft::testing::Chi2Test(obs, expct);
    EXPECT_GT(r.p_value, 1e-3) << "band " << b << ": " << r.ToString();
  }
}

TEST(Cylinder, DistanceToWallCases) {
  const double R = 2.0;
  EXPECT_NEAR(DistanceToWall(0, 0, Vec3(1, 0, 0), R), 2.0, 1e-15);
  EXPECT_NEAR(DistanceToWall(R, 0, Vec3(-1, 0, 0), R), 4.0, 1e-15);   // full chord from the wall
  EXPECT_NEAR(DistanceToWall(R, 0, Vec3(1, 0, 0), R), 0.0, 1e-15);    // leaving: no distance
  EXPECT_TRUE(std::isinf(DistanceToWall(0.5, 0, Vec3(0, 0, 1), R)));  // along the axis
  // Oblique: the 3-D distance is the transverse chord over the transverse length.
  const double s = std::sqrt(0.5);
  EXPECT_NEAR(DistanceToWall(0, 0, Vec3(s, 0, s), R), R / s, 1e-14);
}

TEST(Cylinder, RepeatedInternalReflectionsStayOnTheWallAndNeverStick) {
  // Rays bouncing inside (mirror reflections) from random wall points, including near-tangent
  // directions: every hit is on the wall and every chord is positive.
  Rng rng(3);
  const double R = 1.0;
  for (int ray = 0; ray < 2000; ++ray) {
    const double psi = kTwoPi * rng.Uniform();
    double px = R * std::cos(psi), py = R * std::sin(psi);
    const double eps = ray % 4 == 0 ? 1e-9 : rng.Uniform() + 1e-3;  // a quarter nearly tangent
    const Vec3 n0(std::cos(psi), std::sin(psi), 0), tau(-std::sin(psi), std::cos(psi), 0);
    Vec3 d = Normalize(-eps * n0 + (2 * rng.Uniform() - 1) * tau + Vec3(0, 0, 2 * rng.Uniform() - 1));
    for (int hit = 0; hit < 200; ++hit) {
      const double t = DistanceToWall(px, py, d, R);
      ASSERT_TRUE(t > 0 && std::isfinite(t)) << "ray " << ray << " hit " << hit << " t=" << t;
      px += t * d.x;
      py += t * d.y;
      ASSERT_NEAR(std::hypot(px, py), R, 1e-9);
      ProjectToWall(&px, &py, R);
      const Vec3 n(px / R, py / R, 0);
      d = Normalize(d - n * (2 * Dot(d, n)));
    }
  }
}

}  // namespace
}  // namespace weft::thread
