// Microfacet distributions: normalisation, the Smith projected-area identity behind Lambda,
// the weak white furnace, published approximations, and finiteness over the roughness range.
// References:
//  - Heitz (2014), "Understanding the masking-shadowing function in microfacet-based BRDFs",
//    JCGT 3(2): eq. (4) normalisation, eq. (17)-(18) projected area cos theta_o (1 + Lambda),
//    sec. 5 the weak white furnace test.
//  - Walter, Marschner, Li, Torrance (2007), "Microfacet models for refraction through rough
//    surfaces", EGSR, eq. (27): rational approximation of the Beckmann G1.
#include "core/optics/microfacet.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/base/rng.h"

namespace weft {
namespace {

const MicrofacetModel kModels[] = {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx};

Vec3 FromAngles(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// Integral over the upper hemisphere of g(wm) dwm with theta mapped as
// theta(v) = atan(s tan(pi v / 2)), s = the smaller roughness, so that nodes crowd where D
// lives for any roughness; midpoint rule in v and phi.
double IntegrateHemisphere(const std::function<double(const Vec3&)>& g, double s, int nv,
                           int nphi) {
  double sum = 0;
  for (int i = 0; i < nv; ++i) {
    const double v = (i + 0.5) / nv;
    const double t = std::tan(0.5 * kPi * v);
    const double theta = std::atan(s * t);
    const double dtheta_dv = s * 0.5 * kPi * (1 + t * t) / (1 + s * s * t * t);
    double ring = 0;
    for (int j = 0; j < nphi; ++j) ring += g(FromAngles(theta, kTwoPi * (j + 0.5) / nphi));
    sum += ring * std::sin(theta) * dtheta_dv;
  }
  return sum * (kTwoPi / nphi) / nv;
}

TEST(Microfacet, ProjectedAreaOfMicrofacetsIsOne) {
  // integral of D(wm) cos theta_m dwm = 1, from alpha = 1e-4 to 1, isotropic and anisotropic.
  // Quadrature error of the mapped midpoint rule: at most 6.5e-7 here; halving the grid changes
  // the result by up to 2e-6, consistent with second-order convergence.
  for (MicrofacetModel m : kModels) {
    for (auto [ax, ay] : {std::pair{1e-4, 1e-4},
                          {0.01, 0.01},
                          {0.1, 0.1},
                          {0.5, 0.5},
                          {1.0, 1.0},
                          {0.05, 0.5},
                          {1.0, 0.2}}) {
      const MicrofacetDistribution d(m, ax, ay);
      const double area = IntegrateHemisphere([&](const Vec3& wm) { return d.D(wm) * wm.z; },
                                              std::min(ax, ay), 4000, 256);
      EXPECT_NEAR(area, 1.0, 1e-6) << d.ToString();
    }
  }
}

TEST(Microfacet, LambdaSatisfiesTheProjectedAreaIdentity) {
  // integral of max(0, w.wm) D(wm) dwm = cos theta (1 + Lambda(w)) (Heitz 2014, eq. 18), which
  // checks the closed forms of Lambda (Beckmann's erfc form, GGX's square root), and
  // integral of (w.wm) D(wm) dwm = cos theta (the unclamped projection, eq. 17).
  for (MicrofacetModel m : kModels) {
    for (auto [ax, ay] : {std::pair{0.05, 0.05}, {0.3, 0.3}, {1.0, 1.0}, {0.1, 0.6}}) {
      const MicrofacetDistribution d(m, ax, ay);
      const double phi = ax == ay ? 0.0 : 0.7;
      for (double theta_deg : {0.0, 30.0, 60.0, 80.0, 88.0}) {
        const Vec3 w = FromAngles(theta_deg * kPi / 180, phi);
        const double s = std::min(ax, ay);
        const double clamped = IntegrateHemisphere(
            [&](const Vec3& wm) { return std::fmax(0.0, Dot(w, wm)) * d.D(wm); }, s, 1000, 512);
        const double signed_area =
            IntegrateHemisphere([&](const Vec3& wm) { return Dot(w, wm) * d.D(wm); }, s, 1000, 512);
        const double expected = w.z * (1 + d.Lambda(w));
        // Quadrature error of this grid: at most 4e-6 over these cases (it falls as the grid is
        // refined); a wrong Lambda would be off by > 1e-3.
        EXPECT_NEAR(clamped / expected, 1.0, 1e-5)
            << d.ToString() << " theta = " << theta_deg << " phi = " << phi;
        EXPECT_NEAR(signed_area, w.z, 1e-5) << d.ToString() << " theta = " << theta_deg;
      }
    }
  }
}

TEST(Microfacet, WeakWhiteFurnace) {
  // integral over the whole sphere of wi of D(wh) G1(wo) / (4 |cos theta_o|) = 1 (Heitz 2014,
  // sec. 5), wh = (wo + wi) / |wo + wi|. Midpoint rule over (theta_i, phi_i); the integrand has
  // a kink where wh leaves the hemisphere, which limits the quadrature to ~1e-4 (measured: at
  // most 4e-4 over these cases); tolerance 1e-3.
  for (MicrofacetModel m : kModels) {
    for (double a : {0.2, 0.5, 1.0}) {
      const MicrofacetDistribution d(m, a, a);
      for (double theta_deg : {0.0, 30.0, 60.0, 80.0}) {
        const Vec3 wo = FromAngles(theta_deg * kPi / 180, 0.3);
        const double g1 = d.G1(wo);
        const int nt = 1600, np = 800;
        double sum = 0;
        for (int i = 0; i < nt; ++i) {
          const double theta = kPi * (i + 0.5) / nt;
          double ring = 0;
          for (int j = 0; j < np; ++j) {
            const Vec3 wi = FromAngles(theta, kTwoPi * (j + 0.5) / np);
            const Vec3 h = wo + wi;
            const double len = Length(h);
            if (len == 0) continue;
            ring += d.D(h / len);
          }
          sum += ring * std::sin(theta);
        }
        const double furnace = sum * (kPi / nt) * (kTwoPi / np) * g1 / (4 * wo.z);
        EXPECT_NEAR(furnace, 1.0, 1e-3) << d.ToString() << " theta_o = " << theta_deg;
      }
    }
  }
}

TEST(Microfacet, BeckmannG1MatchesWalterRationalApproximation) {
  // Walter et al. 2007 eq. 27: G1 ~ (3.535 a + 2.181 a^2) / (1 + 2.276 a + 2.577 a^2) for a < 1.6
  // (else 1), a = 1 / (alpha tan theta). Its error is a few tenths of a percent (0.31 % at most
  // on this grid, found by comparing with the exact form); we require agreement to 0.5 %.
  const MicrofacetDistribution d(MicrofacetModel::kBeckmann, 0.4, 0.4);
  for (double theta_deg = 5; theta_deg < 89.5; theta_deg += 1) {
    const double theta = theta_deg * kPi / 180;
    const double a = 1 / (0.4 * std::tan(theta));
    const double approx =
        a < 1.6 ? (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a) : 1.0;
    EXPECT_NEAR(d.G1(FromAngles(theta, 0)) / approx, 1.0, 5e-3) << "theta = " << theta_deg;
  }
}

TEST(Microfacet, GgxLambdaClosedForm) {
  // Isotropic GGX: Lambda = (sqrt(1 + alpha^2 tan^2 theta) - 1) / 2 (Walter et al. 2007, eq. 34).
  for (double a : {1e-4, 0.2, 1.0}) {
    const MicrofacetDistribution d(MicrofacetModel::kGgx, a, a);
    for (double theta_deg : {1.0, 20.0, 45.0, 70.0, 89.0}) {
      const double t = std::tan(theta_deg * kPi / 180);
      const double expected = 0.5 * (std::sqrt(1 + a * a * t * t) - 1);
      EXPECT_NEAR(d.Lambda(FromAngles(theta_deg * kPi / 180, 1.1)), expected,
                  1e-13 + 1e-12 * expected);
    }
  }
}

TEST(Microfacet, LimitsAndSymmetries) {
  for (MicrofacetModel m : kModels) {
    const MicrofacetDistribution d(m, 0.3, 0.3);
    EXPECT_EQ(d.Lambda(Vec3(0, 0, 1)), 0.0);
    EXPECT_EQ(d.G1(Vec3(0, 0, 1)), 1.0);
    EXPECT_EQ(d.G1(Vec3(1, 0, 0)), 0.0);  // grazing: fully masked
    EXPECT_EQ(d.D(Vec3(1, 0, 0)), 0.0);
    EXPECT_EQ(d.D(Vec3(0, 0, -1)), 0.0);
    EXPECT_EQ(d.VisibleD(Vec3(0, 0, -1), Vec3(0, 0, 1)), 0.0);
    // D at the normal: 1 / (pi alpha^2) for both models.
    EXPECT_NEAR(d.D(Vec3(0, 0, 1)), 1 / (kPi * 0.09), 1e-12);
    // Lambda grows monotonically towards grazing; G2 <= min(G1(wo), G1(wi)).
    double prev = -1;
    for (double t = 0; t < 90; t += 5) {
      const double l = d.Lambda(FromAngles(t * kPi / 180, 0.2));
      EXPECT_GE(l, prev);
      prev = l;
    }
    const Vec3 a = FromAngles(0.4, 0.1), b = FromAngles(1.2, 2.0);
    EXPECT_LE(d.G2(a, b), std::min(d.G1(a), d.G1(b)));
    EXPECT_EQ(d.G2(a, b), d.G2(b, a));
    // Isotropy: D and Lambda do not depend on the azimuth.
    EXPECT_NEAR(d.D(FromAngles(0.3, 0.0)), d.D(FromAngles(0.3, 2.1)), 1e-12);
    EXPECT_NEAR(d.Lambda(FromAngles(1.3, 0.0)), d.Lambda(FromAngles(1.3, 2.1)), 1e-12);
  }
}

TEST(Microfacet, FiniteFromRoughness1e4To1) {
  Rng rng(21);
  for (MicrofacetModel m : kModels) {
    for (auto [ax, ay] : {std::pair{1e-4, 1e-4}, {1.0, 1.0}, {1e-4, 1.0}}) {
      const MicrofacetDistribution d(m, ax, ay);
      std::vector<Vec3> dirs = {Vec3(0, 0, 1), Vec3(1, 0, 0), Normalize(Vec3(1, 1, 1e-300)),
                                Normalize(Vec3(1, 0, 1e-12)), Normalize(Vec3(1e-12, 0, 1))};
      for (int i = 0; i < 2000; ++i) {
        const Vec3 w = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
        dirs.push_back(w);
      }
      for (const Vec3& w : dirs) {
        const double lambda = d.Lambda(w);
        ASSERT_FALSE(std::isnan(lambda)) << d.ToString() << " w = " << w.ToString();
        ASSERT_GE(lambda, 0.0);
        ASSERT_TRUE(std::isfinite(d.G1(w)));
        ASSERT_TRUE(std::isfinite(d.D(w)) && d.D(w) >= 0) << d.ToString() << w.ToString();
        if (!(w.z > 0)) continue;
        for (Point2 u : {Point2{0, 0}, Point2{0.5, 0.5}, Point2{0.999999999, 0.999999999},
                         Point2{rng.Uniform(), rng.Uniform()}, Point2{1e-300, 0.25}}) {
          const Vec3 wm = d.SampleVisibleNormal(w, u);
          ASSERT_TRUE(IsFinite(wm)) << d.ToString() << " w = " << w.ToString();
          ASSERT_NEAR(Length(wm), 1.0, 1e-12);
          ASSERT_GE(wm.z, 0.0);
          const double vd = d.VisibleD(w, wm);
          ASSERT_TRUE(std::isfinite(vd) && vd >= 0) << d.ToString() << " wm = " << wm.ToString();
        }
      }
    }
  }
}

TEST(Microfacet, SmoothLimitIsAMirror) {
  // alpha = 1e-4: no masking except within ~1e-4 rad of grazing, and visible normals are the
  // macro normal: tilt beyond t = 1.4e-3 rad (wm.z < 1 - 1e-6) has probability about
  // exp(-t^2 / alpha^2) = e^-200 for Beckmann and alpha^2 / t^2 = 0.5 % for GGX's heavy tail.
  // Over 2000 draws: Beckmann none; GGX below 2 % (mean 10, sd ~3 draws).
  for (MicrofacetModel m : kModels) {
    const MicrofacetDistribution d(m, 1e-4, 1e-4);
    Rng rng(22);
    for (double theta_deg : {0.0, 45.0, 85.0, 89.0}) {
      const Vec3 w = FromAngles(theta_deg * kPi / 180, 0.5);
      EXPECT_NEAR(d.G1(w), 1.0, 1e-3) << theta_deg;
      int tilted = 0;
      const int n = 2000;
      for (int i = 0; i < n; ++i) {
        const Vec3 wm = d.SampleVisibleNormal(w, {rng.Uniform(), rng.Uniform()});
        tilted += wm.z < 1 - 1e-6;
      }
      if (m == MicrofacetModel::kBeckmann) {
        EXPECT_EQ(tilted, 0) << "theta = " << theta_deg;
      } else {
        EXPECT_LT(tilted, 0.02 * n) << "theta = " << theta_deg;
      }
    }
  }
}

TEST(Microfacet, CreateValidatesRoughness) {
  for (double bad : {0.0, -0.1, 5e-5, 1.5, double(NAN), double(INFINITY)}) {
    const auto dx = MicrofacetDistribution::Create(MicrofacetModel::kBeckmann, bad, 0.5);
    ASSERT_FALSE(dx.ok()) << bad;
    EXPECT_EQ(dx.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(dx.status().message().find("alpha_x"), std::string::npos) << dx.status().ToString();
    const auto dy = MicrofacetDistribution::Create(MicrofacetModel::kGgx, 0.5, bad);
    ASSERT_FALSE(dy.ok());
    EXPECT_NE(dy.status().message().find("alpha_y"), std::string::npos) << dy.status().ToString();
  }
  EXPECT_TRUE(MicrofacetDistribution::Create(MicrofacetModel::kGgx, 1e-4, 1.0).ok());
}

TEST(ErfcInv, InvertsErfcOverItsRange) {
  for (double z = 1e-300; z < 1; z *= 7.3) {
    const double x = ErfcInv(z);
    EXPECT_NEAR(std::erfc(x) / z, 1.0, 1e-12) << "z = " << z;
    // erfc(-x) = 2 - z; 2 - z is only representable with relative precision for z >~ 1e-6,
    // where one rounding moves the root by < 1e-10.
    if (z > 1e-6) {
      EXPECT_NEAR(ErfcInv(2 - z), -x, 1e-9 * (1 + std::fabs(x))) << "z = " << z;
    }
  }
  EXPECT_EQ(ErfcInv(0.0), INFINITY);
  EXPECT_EQ(ErfcInv(2.0), -INFINITY);
  EXPECT_EQ(ErfcInv(1.0), 0.0);
  // Known value: erfc(1) = 0.157299207050285 (Abramowitz & Stegun, table 7.1).
  EXPECT_NEAR(ErfcInv(0.157299207050285), 1.0, 1e-12);
}

TEST(BeckmannVisibleSlopes, MeanSlopeMatchesAnalyticValue) {
  // In the standard configuration the mean x slope of visible normals is the first moment of
  // (cos t - x sin t) exp(-x^2) on x < a = cot t over its mass, both in closed form:
  // mass = (sqrt(pi)/2) (1 + erf a) cos t + sin t exp(-a^2) / 2,
  // first moment = -cos t exp(-a^2) / 2 - sin t (sqrt(pi)/4) (1 + erf a) + sin t a exp(-a^2)/2.
  // Standard error from the sample variance; 5 sigma.
  for (double theta_deg : {10.0, 45.0, 75.0, 89.0}) {
    const double t = theta_deg * kPi / 180, c = std::cos(t), s = std::sin(t), a = c / s;
    const double sp = std::sqrt(kPi);
    const double mass = 0.5 * sp * (1 + std::erf(a)) * c + 0.5 * s * std::exp(-a * a);
    const double m1 = -0.5 * c * std::exp(-a * a) - 0.25 * sp * s * (1 + std::erf(a)) +
                      0.5 * s * a * std::exp(-a * a);
    const double mean = m1 / mass;
    Rng rng(23);
    const int n = 200000;
    double sum = 0, sum2 = 0, sum_y = 0;
    for (int i = 0; i < n; ++i) {
      const Point2 p = SampleBeckmannVisibleSlopes(c, {rng.Uniform(), rng.Uniform()});
      ASSERT_LE(p.x, a + 1e-12);
      sum += p.x;
      sum2 += p.x * p.x;
      sum_y += p.y;
    }
    const double est = sum / n, var = sum2 / n - est * est;
    EXPECT_NEAR(est, mean, 5 * std::sqrt(var / n)) << "theta = " << theta_deg;
    EXPECT_NEAR(sum_y / n, 0.0, 5 * std::sqrt(0.5 / n));
  }
}

}  // namespace
}  // namespace weft
