// The Cook-Torrance lobe: reciprocity, shared early-outs of Eval / Pdf / Sample, energy
// (albedo <= 1 with F = 1, albedo quadrature against independent Monte Carlo), the smooth limit,
// finiteness at roughness 1e-4 and 1, the sanitiser and the world-frame wrapper.
#include "core/optics/cook_torrance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/base/rng.h"
#include "core/optics/fresnel.h"
#include "core/optics/surface_bsdf.h"

namespace weft {
namespace {

const MicrofacetModel kModels[] = {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx};

Vec3 FromAngles(double theta_deg, double phi) {
  const double t = theta_deg * kPi / 180;
  return {std::sin(t) * std::cos(phi), std::sin(t) * std::sin(phi), std::cos(t)};
}

std::vector<CookTorranceLobe> Lobes(FresnelMode mode = FresnelMode::kDielectric) {
  std::vector<CookTorranceLobe> lobes;
  for (MicrofacetModel m : kModels) {
    for (auto [ax, ay] :
         {std::pair{1e-4, 1e-4}, {0.05, 0.05}, {0.3, 0.3}, {1.0, 1.0}, {0.1, 0.5}}) {
      lobes.emplace_back(MicrofacetDistribution(m, ax, ay), 1.5, mode);
    }
  }
  return lobes;
}

TEST(CookTorrance, ReciprocalBitForBit) {
  Rng rng(31);
  for (const CookTorranceLobe& lobe : Lobes()) {
    for (int i = 0; i < 5000; ++i) {
      const Vec3 a = SampleUniformSphere({rng.Uniform(), rng.Uniform()});
      const Vec3 b = SampleUniformSphere({rng.Uniform(), rng.Uniform()});
      ASSERT_EQ(lobe.Eval(a, b), lobe.Eval(b, a))
          << lobe.ToString() << " a = " << a.ToString() << " b = " << b.ToString();
    }
  }
}

TEST(CookTorrance, SampleReturnsEvalAndPdfOfItsDirection) {
  Rng rng(32);
  for (const CookTorranceLobe& lobe : Lobes()) {
    for (int i = 0; i < 3000; ++i) {
      const Vec3 wo = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
      const std::optional<BsdfSample> s = lobe.Sample(wo, {rng.Uniform(), rng.Uniform()});
      if (!s) continue;
      ASSERT_GT(s->wi.z, 0.0);
      ASSERT_NEAR(Length(s->wi), 1.0, 1e-12);
      ASSERT_EQ(s->f, lobe.Eval(wo, s->wi)) << s->ToString();
      ASSERT_EQ(s->pdf, lobe.Pdf(wo, s->wi)) << s->ToString();
      ASSERT_TRUE(std::isfinite(s->f) && std::isfinite(s->pdf) && s->pdf > 0) << s->ToString();
    }
  }
}

TEST(CookTorrance, EvalAndPdfAreZeroWhereSampleReturnsNothing) {
  Rng rng(33);
  for (const CookTorranceLobe& lobe : Lobes()) {
    int declined = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vec3 wo = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
      const Point2 u{rng.Uniform(), rng.Uniform()};
      if (lobe.Sample(wo, u)) continue;
      ++declined;
      // The direction Sample would have produced lies below the surface: Eval and Pdf give 0.
      const Vec3 wm = lobe.distribution().SampleVisibleNormal(wo, u);
      const Vec3 wi = Normalize(-wo + wm * (2 * Dot(wo, wm)));
      EXPECT_EQ(lobe.Eval(wo, wi), 0.0) << lobe.ToString() << " wi = " << wi.ToString();
      EXPECT_EQ(lobe.Pdf(wo, wi), 0.0) << lobe.ToString() << " wi = " << wi.ToString();
    }
    // Directions below the surface on either side.
    for (int i = 0; i < 200; ++i) {
      const Vec3 up = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
      const Vec3 down = -SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
      EXPECT_FALSE(lobe.Sample(down, {rng.Uniform(), rng.Uniform()}));
      EXPECT_EQ(lobe.Eval(up, down), 0.0);
      EXPECT_EQ(lobe.Eval(down, up), 0.0);
      EXPECT_EQ(lobe.Pdf(up, down), 0.0);
      EXPECT_EQ(lobe.Pdf(down, up), 0.0);
      EXPECT_EQ(lobe.Albedo(down), 0.0);
    }
    EXPECT_FALSE(lobe.Sample(Vec3(1, 0, 0), {0.3, 0.3}));  // grazing wo
    EXPECT_EQ(lobe.Eval(Vec3(1, 0, 0), Vec3(0, 0, 1)), 0.0);
    if (lobe.distribution().alpha_x() >= 0.3) {
      EXPECT_GT(declined, 0) << lobe.ToString() << ": rough lobes lose some reflections";
    }
  }
}

// Independent Monte Carlo estimate of rho(wo) = integral of f cos theta_i dwi with wi drawn
// cosine-weighted (weight pi f), and its standard error.
std::pair<double, double> AlbedoByCosineSampling(const CookTorranceLobe& lobe, const Vec3& wo,
                                                 int n, uint64_t seed) {
  Rng rng(seed);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 wi = SampleCosineHemisphere({rng.Uniform(), rng.Uniform()});
    const double w = kPi * lobe.Eval(wo, wi);
    sum += w;
    sum2 += w * w;
  }
  const double mean = sum / n;
  return {mean, std::sqrt(std::fmax(0.0, sum2 / n - mean * mean) / n)};
}

TEST(CookTorrance, AlbedoAtMostOneWithUnitFresnel) {
  // F = 1: every microfacet is a perfect mirror; single scattering loses energy to masking, so
  // rho <= 1 (Monte Carlo estimate <= 1 + 4 sigma), and the quadrature agrees with the Monte
  // Carlo estimate within 4 sigma plus the quadrature's 1e-3 error bound.
  int case_index = 0;
  for (const CookTorranceLobe& lobe : Lobes(FresnelMode::kUnit)) {
    if (lobe.distribution().alpha_x() < 0.3) continue;  // peaked lobes: cosine sampling too noisy
    for (double theta : {0.0, 30.0, 60.0, 80.0}) {
      const Vec3 wo = FromAngles(theta, 0.4);
      const auto [mc, se] = AlbedoByCosineSampling(lobe, wo, 400000, 100 + case_index++);
      const double quad = lobe.Albedo(wo);
      EXPECT_LE(mc, 1.0 + 4 * se) << lobe.ToString() << " theta = " << theta;
      EXPECT_LE(quad, 1.0) << lobe.ToString() << " theta = " << theta;
      EXPECT_GT(quad, 0.0) << lobe.ToString() << " theta = " << theta;
      EXPECT_NEAR(quad, mc, 4 * se + 1e-3)
          << lobe.ToString() << " theta = " << theta << " (se = " << se << ")";
    }
  }
}

TEST(CookTorrance, AlbedoQuadratureConverges) {
  // The documented 1e-3 quadrature error at the default resolution n. The midpoint rule's error
  // is dominated by the cells cut by the horizon (where the reflection leaves the hemisphere),
  // e(n) ~ c / n, so |rho_n - rho_2n| = e(n) / 2: require it below 5e-4.
  for (const CookTorranceLobe& lobe : Lobes()) {
    for (double theta : {0.0, 45.0, 75.0, 85.0}) {
      const Vec3 wo = FromAngles(theta, 0.9);
      const double a = lobe.Albedo(wo);
      const double fine = lobe.Albedo(wo, 2 * CookTorranceLobe::kAlbedoResolution);
      EXPECT_NEAR(a, fine, 5e-4) << lobe.ToString() << " theta = " << theta;
      EXPECT_NEAR(lobe.TransmittedFraction(wo), 1.0 - a, 1e-15);
    }
  }
}

TEST(CookTorrance, SmoothLimitReflectsTheFresnelFraction) {
  // alpha = 1e-4: rho(wo) equals the smooth-interface Fresnel reflectance (4 % at normal
  // incidence for eta = 1.5), and the transmitted fraction equals 1 - F. Masking at 1e-4 is
  // below 1e-4 for theta <= 85 degrees.
  for (MicrofacetModel m : kModels) {
    const CookTorranceLobe lobe(MicrofacetDistribution(m, 1e-4, 1e-4), 1.5);
    for (double theta : {0.0, 20.0, 45.0, 70.0, 85.0}) {
      const Vec3 wo = FromAngles(theta, 0.2);
      const double fresnel = FresnelDielectric(wo.z, 1.5);
      EXPECT_NEAR(lobe.Albedo(wo), fresnel, 1e-4 + 2e-3 * fresnel)
          << MicrofacetModelName(m) << " theta = " << theta;
      EXPECT_NEAR(lobe.TransmittedFraction(wo), lobe.SmoothTransmittance(wo.z),
                  1e-4 + 2e-3 * fresnel);
    }
    const CookTorranceLobe mirror(MicrofacetDistribution(m, 1e-4, 1e-4), 1.5, FresnelMode::kUnit);
    EXPECT_NEAR(mirror.Albedo(FromAngles(30, 0)), 1.0, 1e-4) << MicrofacetModelName(m);
  }
}

TEST(CookTorrance, RoughnessExtremesStayFinite) {
  Rng rng(34);
  for (MicrofacetModel m : kModels) {
    for (double a : {1e-4, 1.0}) {
      const CookTorranceLobe lobe(MicrofacetDistribution(m, a, a), 1.5);
      std::vector<Vec3> dirs = {Vec3(0, 0, 1), Normalize(Vec3(1, 0, 1e-12)),
                                Normalize(Vec3(1e-9, 0, 1)), Normalize(Vec3(-1, 1e-3, 1e-300))};
      for (int i = 0; i < 500; ++i)
        dirs.push_back(SampleUniformSphere({rng.Uniform(), rng.Uniform()}));
      for (const Vec3& wo : dirs) {
        for (const Vec3& wi : {dirs[0], dirs[1], dirs[5], Vec3(-wo.x, -wo.y, wo.z)}) {
          const double f = lobe.Eval(wo, wi), p = lobe.Pdf(wo, wi);
          ASSERT_TRUE(std::isfinite(f) && f >= 0)
              << lobe.ToString() << wo.ToString() << wi.ToString();
          ASSERT_TRUE(std::isfinite(p) && p >= 0)
              << lobe.ToString() << wo.ToString() << wi.ToString();
        }
        const std::optional<BsdfSample> s = lobe.Sample(wo, {rng.Uniform(), rng.Uniform()});
        if (s) {
          ASSERT_TRUE(SanitizeSample(s).has_value()) << lobe.ToString() << " " << s->ToString();
        }
        const double rho = lobe.Albedo(wo, 16);
        ASSERT_TRUE(std::isfinite(rho) && rho >= 0 && rho <= 1) << lobe.ToString() << wo.ToString();
      }
    }
  }
}

TEST(CookTorrance, SpecularPeakOfASmoothSurface) {
  // With alpha -> 0 the lobe concentrates on the mirror direction: f(wo, mirror(wo)) ~ F D(n) /
  // (4 cos^2) = F / (4 pi alpha^2 cos^2) for wo at normal incidence, times G2 ~ 1.
  const double a = 1e-3;
  const CookTorranceLobe lobe(MicrofacetDistribution(MicrofacetModel::kBeckmann, a, a), 1.5);
  const Vec3 n(0, 0, 1);
  EXPECT_NEAR(lobe.Eval(n, n) / (0.04 / (4 * kPi * a * a)), 1.0, 1e-6);
}

TEST(CookTorrance, CreateValidatesEta) {
  const MicrofacetDistribution d(MicrofacetModel::kBeckmann, 0.3, 0.3);
  for (double bad : {0.0, -1.5, double(NAN), double(INFINITY)}) {
    const auto lobe = CookTorranceLobe::Create(d, bad);
    ASSERT_FALSE(lobe.ok());
    EXPECT_EQ(lobe.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(lobe.status().message().find("eta"), std::string::npos);
  }
  EXPECT_TRUE(CookTorranceLobe::Create(d, 1.557).ok());
}

TEST(SanitizeSample, DropsUnusableSamples) {
  const Vec3 up(0, 0, 1);
  EXPECT_FALSE(SanitizeSample(std::nullopt));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, 1.0, 0.0}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, 1.0, -1.0}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, 1.0, double(NAN)}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, 1.0, double(INFINITY)}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, double(NAN), 1.0}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{up, -0.5, 1.0}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{Vec3(0, 0, 2), 1.0, 1.0}));
  EXPECT_FALSE(SanitizeSample(BsdfSample{Vec3(double(NAN), 0, 1), 1.0, 1.0}));
  EXPECT_TRUE(SanitizeSample(BsdfSample{up, 0.0, 1.0}));
  EXPECT_TRUE(SanitizeSample(BsdfSample{up, 2.0, 3.0}));
  const BsdfSample shown{up, 2.0, 3.0};
  EXPECT_NE(shown.ToString().find("pdf=3"), std::string::npos) << shown.ToString();
}

TEST(SurfaceBsdf, WorldFrameMatchesLocalLobe) {
  const CookTorranceLobe lobe(MicrofacetDistribution(MicrofacetModel::kGgx, 0.1, 0.4), 1.5);
  const Vec3 n = Normalize(Vec3(0.3, -0.5, 0.8));
  const Vec3 s = Normalize(Cross(Vec3(0, 0, 1), n));
  const Frame frame = Frame::FromNormalTangent(n, s);
  const SurfaceBsdf bsdf(frame, lobe);
  Rng rng(35);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 wo_local = SampleUniformHemisphere({rng.Uniform(), rng.Uniform()});
    const Vec3 wo = frame.FromLocal(wo_local);
    const Point2 u{rng.Uniform(), rng.Uniform()};
    const std::optional<BsdfSample> world = bsdf.Sample(wo, u);
    const std::optional<BsdfSample> local = lobe.Sample(wo_local, u);
    ASSERT_EQ(world.has_value(), local.has_value());
    if (!world) continue;
    EXPECT_NEAR(Length(world->wi - frame.FromLocal(local->wi)), 0.0, 1e-12);
    EXPECT_GT(Dot(world->wi, n), 0.0);
    EXPECT_NEAR(bsdf.Eval(wo, world->wi), local->f, 1e-9 * (1 + local->f));
    EXPECT_NEAR(bsdf.Pdf(wo, world->wi), local->pdf, 1e-9 * (1 + local->pdf));
  }
  EXPECT_NEAR(bsdf.Albedo(frame.FromLocal(FromAngles(40, 1))), lobe.Albedo(FromAngles(40, 1)),
              1e-9);
}

}  // namespace
}  // namespace weft
