// Hard cases of the optics: phase functions with g = +-0.999, microfacet roughness at both ends of
// its range (1e-4 and 1), Fresnel at exactly normal and at grazing (89.99 degrees) incidence and
// at an index-matched interface. All pure functions (no loops beyond fixed quadratures): bounded
// time by construction; single-threaded.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "core/medium/phase.h"
#include "core/medium/tabulated_phase.h"
#include "core/optics/cook_torrance.h"
#include "core/optics/fresnel.h"
#include "core/optics/microfacet.h"
#include "core/thread/spectral_phase.h"

namespace weft::stability {
namespace {

constexpr double kDeg = kPi / 180;

// 2 pi integral_{-1}^{1} p dmu and 2 pi integral mu p dmu: each half [0, 1] and [-1, 0] in t = 1 - |mu|
// on a log grid from 1e-14 to 1 (trapezoid, 100k nodes each) resolves a peak of width 1e-3 at
// either end to ~1e-8.
void Moments(const PhaseFunction& p, double* norm, double* mean) {
  const int n = 100000;
  const double l0 = std::log(1e-14);
  double s0 = 0, s1 = 0;
  for (double sign : {1.0, -1.0}) {
    double t_prev = 0, f_prev = p.Eval(sign);
    for (int i = 0; i <= n; ++i) {
      const double t = std::exp(l0 - l0 * i / n);
      const double f = p.Eval(sign * (1.0 - t));
      s0 += 0.5 * (f + f_prev) * (t - t_prev);
      s1 += sign * 0.5 * (f * (1.0 - t) + f_prev * (1.0 - t_prev)) * (t - t_prev);
      t_prev = t;
      f_prev = f;
    }
  }
  *norm = 2 * kPi * s0;
  *mean = 2 * kPi * s1;
}

TEST(OpticsStability, HenyeyGreensteinNearOne) {
  // g = 0.999: the density spans 1e9 between forward (~1.3e5 /sr) and backward (~1.3e-4 /sr),
  // and the textbook inverse CDF cancels catastrophically (1 - g^2 over 1 - g + 2 g u).
  for (double g : {0.999, -0.999, 0.9999}) {
    const HenyeyGreensteinPhase p(g);
    double norm, mean;
    Moments(p, &norm, &mean);
    EXPECT_NEAR(norm, 1.0, 1e-6) << g;
    EXPECT_NEAR(mean, g, 1e-6) << g;
    // Sampling: stratified u gives the mean cosine to ~1/N^2 (deterministic, no noise); samples
    // in [-1, 1] and non-decreasing in u.
    const int n = 200000;
    double sum = 0, prev = -1;
    for (int i = 0; i < n; ++i) {
      const double mu = p.SampleCosTheta((i + 0.5) / n);
      ASSERT_TRUE(mu >= -1 && mu <= 1) << g << " " << mu;
      ASSERT_GE(mu, prev) << g << " u=" << (i + 0.5) / n;
      prev = mu;
      sum += mu;
    }
    EXPECT_NEAR(sum / n, g, 2e-4) << g;
    for (double u : {0.0, 1e-300, std::nextafter(1.0, 0.0)}) {
      const double mu = p.SampleCosTheta(u);
      EXPECT_TRUE(mu >= -1 && mu <= 1) << g << " u=" << u << " mu=" << mu;
    }
  }
}

TEST(OpticsStability, TabulatedPhaseOfNearlyForwardHg) {
  // The tracer samples tables, not HG: a peak of width 1e-3 rad must be resolved by the adaptive
  // tabulation (medium) and by the thread's common spectral grid (down to 1e-5 rad).
  const HenyeyGreensteinPhase hg(0.999);
  TabulationReport rep;
  auto t = TabulatedPhase::FromScalarFunction([&](double mu) { return hg.Eval(mu); }, {}, &rep);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_NEAR(t->MeanCosine(), 0.999, 1e-4) << rep.ToString();
  auto shared = std::make_shared<HenyeyGreensteinPhase>(0.999);
  auto table = thread::SpectralPhaseTable::Build({shared});
  ASSERT_TRUE(table.ok()) << table.status().ToString();
  EXPECT_LT(table->MaxMeanCosineError(), 1e-3);
  for (double u : {0.0, 0.5, std::nextafter(1.0, 0.0)}) {
    const double mu = table->Sample(0, u);
    EXPECT_TRUE(mu >= -1 && mu <= 1) << mu;
  }
}

std::vector<Vec3> HardDirections() {
  std::vector<Vec3> out = {Vec3(0, 0, 1)};
  for (double th : {1e-8, 30 * kDeg, 60 * kDeg, 89.0 * kDeg, 89.99 * kDeg, 90 * kDeg - 1e-9})
    for (double ph : {0.0, 0.7, kPi / 2, 3.0})
      out.push_back(Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
  return out;
}

TEST(OpticsStability, RoughnessAtBothEndsOfItsRange) {
  // alpha = 1e-4: D peaks at ~1/(pi alpha^2) = 3e7 /sr and Lambda's argument 1/(alpha tan theta)
  // is huge; alpha = 1: Lambda at grazing is large and G2 -> 0. Everything must stay finite.
  for (MicrofacetModel model : {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx}) {
    for (double alpha : {1e-4, 1.0}) {
      auto dist = MicrofacetDistribution::Create(model, alpha, alpha);
      ASSERT_TRUE(dist.ok());
      const CookTorranceLobe lobe(*dist, 1.557);
      const CookTorranceLobe unit(*dist, 1.557, FresnelMode::kUnit);
      const auto dirs = HardDirections();
      for (const Vec3& wo : dirs) {
        const double lam = dist->Lambda(wo);
        EXPECT_TRUE(lam >= 0 && std::isfinite(lam)) << alpha << " " << wo.z;
        for (double u0 : {0.0, 0.5, std::nextafter(1.0, 0.0)})
          for (double u1 : {0.0, 0.25, std::nextafter(1.0, 0.0)}) {
            const Vec3 wm = dist->SampleVisibleNormal(wo, {u0, u1});
            EXPECT_TRUE(IsFinite(wm) && wm.z >= 0 && std::abs(Length(wm) - 1) < 1e-9)
                << MicrofacetModelName(model) << " alpha=" << alpha << " wo.z=" << wo.z << " u=" << u0 << "," << u1;
          }
        for (const Vec3& wi : dirs) {
          const double f = lobe.Eval(wo, wi), pdf = lobe.Pdf(wo, wi);
          EXPECT_TRUE(std::isfinite(f) && f >= 0) << alpha << " " << wo.z << " " << wi.z << " f=" << f;
          EXPECT_TRUE(std::isfinite(pdf) && pdf >= 0) << alpha << " pdf=" << pdf;
        }
        const double rho = lobe.Albedo(wo), rho1 = unit.Albedo(wo);
        EXPECT_TRUE(rho >= 0 && rho <= 1) << alpha << " " << wo.z << " rho=" << rho;
        // Lossless microsurface: rho <= 1 (single scattering loses energy, never creates it);
        // 1e-3 is the stated quadrature error of Albedo.
        EXPECT_TRUE(rho1 >= 0 && rho1 <= 1 + 1e-3) << alpha << " " << wo.z << " rho1=" << rho1;
      }
      if (alpha == 1e-4) {
        // Smooth limit: rho -> Fresnel reflectance (cook_torrance.h), away from grazing where the
        // lobe's width alpha is comparable to the angle from the horizon.
        for (double th : {0.0, 30 * kDeg, 60 * kDeg}) {
          const Vec3 wo(std::sin(th), 0, std::cos(th));
          EXPECT_NEAR(lobe.Albedo(wo), FresnelDielectric(std::cos(th), 1.557), 2e-3) << th;
        }
      }
    }
  }
}

TEST(OpticsStability, FresnelAtNormalGrazingAndMatchedIndex) {
  for (double eta : {1.557, 2.5, 1.0 / 2.5, 1.0 + 1e-12}) {
    // Normal incidence: ((eta - 1) / (eta + 1))^2 (Born & Wolf 1999, eq. 1.5.(23)).
    EXPECT_NEAR(FresnelDielectric(1.0, eta), Sqr((eta - 1) / (eta + 1)), 1e-15) << eta;
    // Grazing: R -> 1 continuously; at 89.99 degrees it is within 1e-3 of 1 for these indices
    // (1 - R ~ 4 cos theta / sqrt(eta^2 - 1) for eta > 1), and it never exceeds 1.
    const double c = std::cos(89.99 * kDeg);
    const double r = FresnelDielectric(c, eta);
    EXPECT_TRUE(r >= 0 && r <= 1) << eta;
    if (std::abs(eta - 1) > 1e-3) EXPECT_GT(r, 0.99) << eta;
    EXPECT_EQ(FresnelDielectric(0.0, eta), eta == 1.0 ? 0.0 : 1.0) << eta;
  }
  // Index-matched: exactly 0 at every angle where cos^2 does not underflow, and refraction leaves
  // the direction unchanged. (At cos = 0 exactly, or cos^2 below the smallest double, the function
  // returns its grazing value 1, the limit for every eta != 1; harmless in the tracers, where a
  // reflected tangent photon keeps its direction.)
  for (double c : {1e-150, 1e-8, 0.3, 1.0}) EXPECT_EQ(FresnelDielectric(c, 1.0), 0.0) << c;
  const Vec3 wi = Normalize(Vec3(0.3, -0.2, 0.9));
  Vec3 wt;
  ASSERT_TRUE(Refract(wi, Vec3(0, 0, 1), 1.0, &wt));
  EXPECT_NEAR(wt.x, -wi.x, 1e-15);
  EXPECT_NEAR(wt.y, -wi.y, 1e-15);
  EXPECT_NEAR(wt.z, -wi.z, 1e-15);
  // From inside a host of 2.5: TIR beyond asin(1/2.5) = 23.58 degrees.
  EXPECT_EQ(FresnelDielectric(std::cos(23.6 * kDeg), 1.0 / 2.5), 1.0);
  EXPECT_LT(FresnelDielectric(std::cos(23.5 * kDeg), 1.0 / 2.5), 1.0);
}

}  // namespace
}  // namespace weft::stability
