// Warps: image on the right set, unit length, round trips Invert(Sample(u)) == u, pdfs that
// integrate to 1, and known moments. The distributions themselves are checked by chi-square in
// optics_chi2_test.
#include "core/optics/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/base/rng.h"

namespace weft {
namespace {

constexpr int kN = 20000;

void ExpectRoundTrip(Point2 u, Point2 back, const char* what, double tol = 1e-9) {
  // phi wraps at 0 / 1.
  double dy = std::fabs(back.y - u.y);
  dy = std::fmin(dy, 1.0 - dy);
  EXPECT_NEAR(back.x, u.x, tol) << what << " u = (" << u.x << ", " << u.y << ")";
  EXPECT_NEAR(dy, 0.0, tol) << what << " u = (" << u.x << ", " << u.y << ")";
}

TEST(Sampling, UniformSphereRoundTripAndMoments) {
  Rng rng(1);
  double mean_z = 0, mean_z2 = 0;
  for (int i = 0; i < kN; ++i) {
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const Vec3 w = SampleUniformSphere(u);
    ASSERT_NEAR(Length(w), 1.0, 1e-12);
    ExpectRoundTrip(u, InvertUniformSphereSample(w), "sphere");
    mean_z += w.z / kN;
    mean_z2 += w.z * w.z / kN;
  }
  // <z> = 0, <z^2> = 1/3; standard errors sqrt(1/3 / N) and sqrt(4/45 / N); 5 sigma.
  EXPECT_NEAR(mean_z, 0.0, 5 * std::sqrt(1.0 / 3 / kN));
  EXPECT_NEAR(mean_z2, 1.0 / 3, 5 * std::sqrt(4.0 / 45 / kN));
  EXPECT_DOUBLE_EQ(UniformSpherePdf() * kFourPi, 1.0);
}

TEST(Sampling, UniformHemisphereRoundTrip) {
  Rng rng(2);
  for (int i = 0; i < kN; ++i) {
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const Vec3 w = SampleUniformHemisphere(u);
    ASSERT_NEAR(Length(w), 1.0, 1e-12);
    ASSERT_GE(w.z, 0.0);
    ExpectRoundTrip(u, InvertUniformHemisphereSample(w), "hemisphere");
  }
  EXPECT_DOUBLE_EQ(UniformHemispherePdf() * kTwoPi, 1.0);
}

TEST(Sampling, ConcentricDiskRoundTripAndContinuity) {
  Rng rng(3);
  for (int i = 0; i < kN; ++i) {
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const Point2 p = SampleUniformDiskConcentric(u);
    ASSERT_LE(p.x * p.x + p.y * p.y, 1.0 + 1e-12);
    const Point2 back = InvertUniformDiskConcentric(p);
    EXPECT_NEAR(back.x, u.x, 1e-9);
    EXPECT_NEAR(back.y, u.y, 1e-9);
  }
  // The centre, the corners and the wedge diagonals.
  const Point2 c = SampleUniformDiskConcentric({0.5, 0.5});
  EXPECT_EQ(c.x, 0.0);
  EXPECT_EQ(c.y, 0.0);
  for (Point2 u : {Point2{0, 0}, Point2{1, 0}, Point2{0, 1}, Point2{1, 1}, Point2{0.75, 0.75}}) {
    const Point2 p = SampleUniformDiskConcentric(u);
    const Point2 back = InvertUniformDiskConcentric(p);
    EXPECT_NEAR(back.x, u.x, 1e-12);
    EXPECT_NEAR(back.y, u.y, 1e-12);
  }
  // Continuity across the wedge boundary |ox| = |oy|.
  const Point2 a = SampleUniformDiskConcentric({0.8, 0.8 - 1e-12});
  const Point2 b = SampleUniformDiskConcentric({0.8, 0.8 + 1e-12});
  EXPECT_NEAR(a.x, b.x, 1e-9);
  EXPECT_NEAR(a.y, b.y, 1e-9);
  // Equal-area: the fraction of samples within radius r is r^2 (5 sigma).
  int inside = 0;
  for (int i = 0; i < kN; ++i) {
    const Point2 p = SampleUniformDiskConcentric({rng.Uniform(), rng.Uniform()});
    inside += (p.x * p.x + p.y * p.y < 0.25);
  }
  EXPECT_NEAR(inside / double(kN), 0.25, 5 * std::sqrt(0.25 * 0.75 / kN));
  EXPECT_DOUBLE_EQ(UniformDiskPdf() * kPi, 1.0);
}

TEST(Sampling, CosineHemisphereRoundTripAndMoments) {
  Rng rng(4);
  double mean_z = 0;
  for (int i = 0; i < kN; ++i) {
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const Vec3 w = SampleCosineHemisphere(u);
    ASSERT_NEAR(Length(w), 1.0, 1e-12);
    ASSERT_GE(w.z, 0.0);
    const Point2 back = InvertCosineHemisphereSample(w);
    EXPECT_NEAR(back.x, u.x, 1e-9);
    EXPECT_NEAR(back.y, u.y, 1e-9);
    mean_z += w.z / kN;
  }
  // <cos theta> = 2/3 under cos / pi, variance 1/2 - 4/9 = 1/18; 5 sigma.
  EXPECT_NEAR(mean_z, 2.0 / 3, 5 * std::sqrt(1.0 / 18 / kN));
  EXPECT_EQ(CosineHemispherePdf(-0.1), 0.0);
  EXPECT_DOUBLE_EQ(CosineHemispherePdf(1.0), kInvPi);
}

TEST(Sampling, UniformConeRoundTripAndBounds) {
  Rng rng(5);
  for (double cos_max : {-1.0, -0.3, 0.0, 0.5, 0.99, 1.0 - 1e-8}) {
    for (int i = 0; i < kN / 4; ++i) {
      const Point2 u{rng.Uniform(), rng.Uniform()};
      const Vec3 w = SampleUniformCone(u, cos_max);
      ASSERT_NEAR(Length(w), 1.0, 1e-12);
      ASSERT_GE(w.z, cos_max - 1e-15) << cos_max;
      ExpectRoundTrip(u, InvertUniformConeSample(w, cos_max), "cone", 1e-7);
    }
  }
  // The whole sphere as a cone: the same pdf as the uniform sphere.
  EXPECT_DOUBLE_EQ(UniformConePdf(-1.0), UniformSpherePdf());
  EXPECT_DOUBLE_EQ(UniformConePdf(0.0), UniformHemispherePdf());
}

TEST(Sampling, PdfsIntegrateToOne) {
  // Midpoint quadrature over (theta, phi); the integrands are smooth, error << 1e-6.
  auto integrate = [](const std::function<double(const Vec3&)>& pdf) {
    const int nt = 800, np = 64;
    double sum = 0;
    for (int i = 0; i < nt; ++i) {
      const double theta = kPi * (i + 0.5) / nt;
      for (int j = 0; j < np; ++j) {
        const double phi = kTwoPi * (j + 0.5) / np;
        const Vec3 w(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                     std::cos(theta));
        sum += pdf(w) * std::sin(theta);
      }
    }
    return sum * (kPi / nt) * (kTwoPi / np);
  };
  EXPECT_NEAR(integrate([](const Vec3&) { return UniformSpherePdf(); }), 1.0, 1e-6);
  EXPECT_NEAR(integrate([](const Vec3& w) { return w.z > 0 ? UniformHemispherePdf() : 0.0; }), 1.0,
              1e-5);
  EXPECT_NEAR(integrate([](const Vec3& w) { return CosineHemispherePdf(w.z); }), 1.0, 1e-5);
}

TEST(Sampling, AzimuthWrapsToZeroTwoPi) {
  EXPECT_EQ(AzimuthOf(1, 0), 0.0);
  EXPECT_NEAR(AzimuthOf(0, -1), 1.5 * kPi, 1e-15);
  EXPECT_EQ(AzimuthOf(-1, -1e-300), kPi);
  EXPECT_LT(AzimuthOf(1, -1e-300), kTwoPi);
  EXPECT_LT(AzimuthOf(1, -1e-17), kTwoPi);
  EXPECT_GE(AzimuthOf(1, -1e-17), 0.0);
}

}  // namespace
}  // namespace weft
