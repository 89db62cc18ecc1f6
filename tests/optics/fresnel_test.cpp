// Smooth dielectric interface: Fresnel reflectance and refraction directions.
// References: the Fresnel equations and their limits as in Born & Wolf, "Principles of Optics"
// (7th ed., 1999), sec. 1.5.2-1.5.3: normal incidence R = ((n-1)/(n+1))^2, Brewster's angle
// tan theta_B = n where R_p = 0, Stokes relations, and energy conservation R + T = 1 with
// T = (n cos theta_t / cos theta_i) |t|^2.
#include "core/optics/fresnel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/rng.h"

namespace weft {
namespace {

const double kIndices[] = {1.0001, 1.33, 1.5, 1.557, 2.4, 4.0};

TEST(FresnelDielectric, NormalIncidenceFromBothSides) {
  for (double n : kIndices) {
    const double expected = Sqr((n - 1) / (n + 1));
    EXPECT_NEAR(FresnelDielectric(1.0, n), expected, 1e-15) << "n = " << n;
    EXPECT_NEAR(FresnelDielectric(1.0, 1.0 / n), expected, 1e-15) << "from inside, n = " << n;
  }
  // The source's fibre index: 4 % at normal incidence.
  EXPECT_NEAR(FresnelDielectric(1.0, 1.5), 0.04, 1e-15);
}

TEST(FresnelDielectric, MatchedIndexReflectsNothing) {
  for (double c : {1.0, 0.7, 0.2, 1e-3}) EXPECT_EQ(FresnelDielectric(c, 1.0), 0.0) << c;
}

TEST(FresnelDielectric, GrazingIncidenceTendsToOne) {
  for (double n : kIndices) {
    EXPECT_EQ(FresnelDielectric(0.0, n), 1.0) << n;
    // Near grazing, expanding r_s and r_p to first order in c = cos theta_i with
    // s = sqrt(n^2 - 1): 1 - R = 2 c (1 + n^2) / s + O(c^2 / s^2). Checked at c << s, to a
    // relative 1e-3 (the O(c / s) remainder is below 1e-4 here, round-off below 1e-4).
    const double slope = 2.0 * (1.0 + n * n) / std::sqrt(n * n - 1.0);
    for (double c : {1e-6, 1e-9, 1e-12}) {
      const double one_minus_r = 1.0 - FresnelDielectric(c, n);
      EXPECT_NEAR(one_minus_r / (slope * c), 1.0, 1e-3) << "n = " << n << " cos = " << c;
    }
  }
}

TEST(FresnelDielectric, BrewsterAngle) {
  // At tan theta_B = n, R_p = 0 and R_s = ((n^2 - 1) / (n^2 + 1))^2 (Born & Wolf 1.5.3).
  for (double n : kIndices) {
    const double cos_b = 1.0 / std::sqrt(1.0 + n * n);
    const double rs = Sqr((n * n - 1) / (n * n + 1));
    EXPECT_NEAR(FresnelDielectric(cos_b, n), 0.5 * rs, 1e-14) << n;
  }
}

TEST(FresnelDielectric, TotalInternalReflectionFromInside) {
  for (double n : kIndices) {
    const double eta = 1.0 / n;  // from inside the denser medium
    const double sin_c = 1.0 / n;
    const double cos_c = std::sqrt(1.0 - sin_c * sin_c);
    // Beyond the critical angle (smaller cosine): total reflection.
    for (double f : {0.999, 0.9, 0.5, 0.0}) {
      const double c = f * cos_c;
      EXPECT_EQ(FresnelDielectric(c, eta), 1.0) << "n = " << n << " cos = " << c;
      const FresnelDielectricTerms t = FresnelDielectricFull(c, eta);
      EXPECT_TRUE(t.tir);
      EXPECT_EQ(t.reflectance, 1.0);
      Vec3 wt;
      const Vec3 wi(std::sqrt(1 - c * c), 0, c);
      EXPECT_FALSE(Refract(wi, Vec3(0, 0, 1), eta, &wt));
    }
    // Just inside the critical angle: partial, and R -> 1 continuously.
    const double c_in = std::min(1.0, cos_c * 1.001 + 1e-6);
    const double r = FresnelDielectric(c_in, eta);
    EXPECT_LT(r, 1.0);
    EXPECT_GT(r, FresnelDielectric(1.0, eta));
  }
}

TEST(FresnelDielectric, StokesReciprocity) {
  // R from outside at theta_i equals R from inside at the refracted angle theta_t.
  Rng rng(11);
  for (double n : kIndices) {
    for (int k = 0; k < 200; ++k) {
      const double ci = std::fmax(rng.Uniform(), 1e-9);
      const FresnelDielectricTerms out = FresnelDielectricFull(ci, n);
      ASSERT_FALSE(out.tir);
      const FresnelDielectricTerms in = FresnelDielectricFull(out.cos_theta_t, 1.0 / n);
      ASSERT_FALSE(in.tir) << "n = " << n << " cos_i = " << ci;
      // The inside evaluation is ill-conditioned near the critical angle (outside grazing):
      // one rounding of its input cosine moves cos theta_t by ~ n^2 eps / cos_i, and R by a few
      // times that. Tolerance: 8 n^2 eps / cos_i + 1e-13.
      const double tol = 8.0 * n * n * 2.2e-16 / ci + 1e-13;
      EXPECT_NEAR(out.reflectance, in.reflectance, tol) << "n = " << n << " cos_i = " << ci;
      // And the inside refraction returns to the outside angle.
      EXPECT_NEAR(in.cos_theta_t, ci, 1e-9) << "n = " << n;
    }
  }
}

TEST(FresnelDielectric, EnergyConservationWithTransmissionAmplitudes) {
  // T from the transmission amplitudes t_s = 2 ci / (ci + eta ct), t_p = 2 ci / (eta ci + ct),
  // T = eta ct / ci |t|^2 (power through the interface, Born & Wolf eq. 1.5.(39)).
  Rng rng(12);
  for (double n : kIndices) {
    for (double eta : {n, 1.0 / n}) {
      for (int k = 0; k < 200; ++k) {
        const double ci = std::fmax(rng.Uniform(), 1e-6);
        const FresnelDielectricTerms f = FresnelDielectricFull(ci, eta);
        if (f.tir) continue;
        const double ct = f.cos_theta_t;
        const double ts = 2 * ci / (ci + eta * ct), tp = 2 * ci / (eta * ci + ct);
        const double t = 0.5 * (eta * ct / ci) * (ts * ts + tp * tp);
        EXPECT_NEAR(f.reflectance + t, 1.0, 1e-12) << "eta = " << eta << " cos_i = " << ci;
      }
    }
  }
}

TEST(FresnelDielectric, FullAgreesWithScalarAndTwoSided) {
  Rng rng(13);
  for (int k = 0; k < 1000; ++k) {
    const double c = rng.Uniform();
    const double eta = 0.25 + 3.75 * rng.Uniform();
    EXPECT_EQ(FresnelDielectricFull(c, eta).reflectance, FresnelDielectric(c, eta));
    EXPECT_EQ(FresnelDielectricTwoSided(c, eta), FresnelDielectric(c, eta));
    EXPECT_EQ(FresnelDielectricTwoSided(-c, eta), FresnelDielectric(c, 1.0 / eta));
  }
}

TEST(Refract, SnellsLawAndReversibility) {
  Rng rng(14);
  const Vec3 n(0, 0, 1);
  for (double index : kIndices) {
    for (double eta : {index, 1.0 / index}) {
      for (int k = 0; k < 300; ++k) {
        const double ci = rng.Uniform();
        const double phi = kTwoPi * rng.Uniform();
        const double si = std::sqrt(1 - ci * ci);
        const Vec3 wi(si * std::cos(phi), si * std::sin(phi), ci);
        Vec3 wt;
        const bool ok = Refract(wi, n, eta, &wt);
        ASSERT_EQ(ok, si < eta) << "eta = " << eta << " sin_i = " << si;
        if (!ok) continue;
        EXPECT_NEAR(Length(wt), 1.0, 1e-12);
        EXPECT_LE(wt.z, 0.0) << "transmitted direction must be on the far side";
        // Snell: n_i sin_i = n_t sin_t, i.e. sin_t = sin_i / eta.
        const double st = std::hypot(wt.x, wt.y);
        EXPECT_NEAR(st * eta, si, 1e-12);
        // Plane of incidence: wt's tangential part is opposite wi's (both point away).
        EXPECT_NEAR(Cross(wi, n).z, 0.0, 1e-12);
        EXPECT_NEAR(Dot(Cross(wi, n), wt), 0.0, 1e-12);
        if (si > 1e-6) {
          EXPECT_LT(wt.x * wi.x + wt.y * wi.y, 0.0);
        }
        // The cosine agrees with FresnelDielectricFull.
        EXPECT_NEAR(-wt.z, FresnelDielectricFull(ci, eta).cos_theta_t, 1e-12);
        // Reversible: refracting wt back from the far side returns wi.
        Vec3 back;
        ASSERT_TRUE(Refract(wt, -n, 1.0 / eta, &back));
        EXPECT_NEAR(back.x, wi.x, 1e-9);
        EXPECT_NEAR(back.y, wi.y, 1e-9);
        EXPECT_NEAR(back.z, wi.z, 1e-9);
      }
    }
  }
}

TEST(Refract, NormalIncidenceGoesStraightThrough) {
  Vec3 wt;
  ASSERT_TRUE(Refract(Vec3(0, 0, 1), Vec3(0, 0, 1), 1.5, &wt));
  EXPECT_EQ(wt, Vec3(0, 0, -1));
}

TEST(Reflect, MirrorsAboutTheNormal) {
  Rng rng(15);
  for (int k = 0; k < 100; ++k) {
    const Vec3 n = Normalize(Vec3(rng.Uniform() - 0.5, rng.Uniform() - 0.5, rng.Uniform() + 0.1));
    const Vec3 w = Normalize(Vec3(rng.Uniform() - 0.5, rng.Uniform() - 0.5, rng.Uniform() - 0.5));
    const Vec3 r = Reflect(w, n);
    EXPECT_NEAR(Dot(r, n), Dot(w, n), 1e-12);
    EXPECT_NEAR(Length(r), 1.0, 1e-12);
    const Vec3 rr = Reflect(r, n);
    EXPECT_NEAR(Length(rr - w), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace weft
