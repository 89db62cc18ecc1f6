// Chi-square goodness-of-fit of every sampler of core/optics against its pdf: the warps, the
// visible-normal samplers of both microfacet models and the Cook-Torrance lobe.
// Each case draws 1e6 samples with its own fixed seed; cells are pooled to >= 5 expected counts.
// The family of cases is tested at significance 0.01 overall, i.e. each case at the
// Sidak-corrected level 1 - 0.99^(1/n) (pbrt-v4's bsdfs_test does the same).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "core/base/rng.h"
#include "core/optics/cook_torrance.h"
#include "core/optics/microfacet.h"
#include "core/optics/sampling.h"
#include "tests/optics/chi2_sphere.h"
#include "tests/support/stats.h"

namespace weft {
namespace {

using testing::DirectionPdf;
using testing::DirectionSampler;

struct Chi2Case {
  std::string name;
  DirectionSampler sample;
  DirectionPdf pdf;
};

Vec3 FromAngles(double theta_deg, double phi_deg) {
  const double t = theta_deg * kPi / 180, p = phi_deg * kPi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

std::string Tag(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string s = buf;
  for (char& c : s) {
    if (c == '.') c = 'p';
    if (c == '-') c = 'm';
  }
  return s;
}

std::vector<Chi2Case> MakeCases() {
  std::vector<Chi2Case> cases;
  // Warps.
  cases.push_back({"UniformSphere", [](Point2 u) { return std::optional(SampleUniformSphere(u)); },
                   [](const Vec3&) { return UniformSpherePdf(); }});
  cases.push_back({"UniformHemisphere",
                   [](Point2 u) { return std::optional(SampleUniformHemisphere(u)); },
                   [](const Vec3& w) { return w.z > 0 ? UniformHemispherePdf() : 0.0; }});
  cases.push_back({"CosineHemisphere",
                   [](Point2 u) { return std::optional(SampleCosineHemisphere(u)); },
                   [](const Vec3& w) { return CosineHemispherePdf(w.z); }});
  // Cone half-angles on cell edges (2-degree cells) so that the pdf's jump is not inside a cell.
  for (double deg : {60.0, 10.0}) {
    const double cos_max = std::cos(deg * kPi / 180);
    cases.push_back(
        {"UniformCone" + Tag(deg),
         [cos_max](Point2 u) { return std::optional(SampleUniformCone(u, cos_max)); },
         [cos_max](const Vec3& w) { return w.z >= cos_max ? UniformConePdf(cos_max) : 0.0; }});
  }

  // Visible normals of wo.
  struct Vndf {
    MicrofacetModel model;
    double ax, ay, theta_o, phi_o;
  };
  const Vndf vndf[] = {
      {MicrofacetModel::kBeckmann, 0.1, 0.1, 30, 0},  {MicrofacetModel::kBeckmann, 0.3, 0.3, 0, 0},
      {MicrofacetModel::kBeckmann, 0.5, 0.5, 70, 40}, {MicrofacetModel::kBeckmann, 1.0, 1.0, 85, 0},
      {MicrofacetModel::kBeckmann, 0.1, 0.4, 60, 30}, {MicrofacetModel::kGgx, 0.1, 0.1, 30, 0},
      {MicrofacetModel::kGgx, 0.3, 0.3, 0, 0},        {MicrofacetModel::kGgx, 0.5, 0.5, 70, 40},
      {MicrofacetModel::kGgx, 1.0, 1.0, 85, 0},       {MicrofacetModel::kGgx, 0.1, 0.4, 60, 30},
  };
  for (const Vndf& c : vndf) {
    const MicrofacetDistribution d(c.model, c.ax, c.ay);
    const Vec3 wo = FromAngles(c.theta_o, c.phi_o);
    cases.push_back({std::string("VisibleNormals_") + MicrofacetModelName(c.model) + "_ax" +
                         Tag(c.ax) + "_ay" + Tag(c.ay) + "_theta" + Tag(c.theta_o),
                     [d, wo](Point2 u) { return std::optional(d.SampleVisibleNormal(wo, u)); },
                     [d, wo](const Vec3& wm) { return d.VisibleD(wo, wm); }});
  }

  // The Cook-Torrance lobe (fibre index 1.5).
  struct Lobe {
    MicrofacetModel model;
    double ax, ay, theta_o, phi_o;
  };
  std::vector<Lobe> lobes;
  for (MicrofacetModel m : {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx}) {
    for (double a : {0.1, 0.3, 1.0}) {
      for (double t : {10.0, 50.0, 80.0}) lobes.push_back({m, a, a, t, 0});
    }
    lobes.push_back({m, 0.08, 0.3, 40, 60});
    lobes.push_back({m, 0.5, 0.15, 75, 120});
  }
  for (const Lobe& c : lobes) {
    const CookTorranceLobe lobe(MicrofacetDistribution(c.model, c.ax, c.ay), 1.5);
    const Vec3 wo = FromAngles(c.theta_o, c.phi_o);
    cases.push_back({std::string("CookTorrance_") + MicrofacetModelName(c.model) + "_ax" +
                         Tag(c.ax) + "_ay" + Tag(c.ay) + "_theta" + Tag(c.theta_o),
                     [lobe, wo](Point2 u) -> std::optional<Vec3> {
                       const std::optional<BsdfSample> s = lobe.Sample(wo, u);
                       if (!s) return std::nullopt;
                       return s->wi;
                     },
                     [lobe, wo](const Vec3& wi) { return lobe.Pdf(wo, wi); }});
  }
  return cases;
}

const std::vector<Chi2Case>& Cases() {
  static const std::vector<Chi2Case> cases = MakeCases();
  return cases;
}

// +1 for the disk test below.
int FamilySize() { return static_cast<int>(Cases().size()) + 1; }

class SamplerChi2 : public ::testing::TestWithParam<int> {};

TEST_P(SamplerChi2, MatchesPdf) {
  const Chi2Case& c = Cases()[GetParam()];
  testing::SphereChi2Options options;
  options.seed = 1000 + GetParam();
  const testing::SphereChi2Outcome r = testing::RunSphereChi2(c.sample, c.pdf, options);
  const double alpha = testing::SidakAlpha(0.01, FamilySize());
  std::printf("%s: %s\n", c.name.c_str(), r.ToString().c_str());
  EXPECT_GT(r.chi2.p_value, alpha) << c.name << ": the sample histogram does not follow the pdf ("
                                   << r.ToString() << ", alpha = " << alpha << ")";
  // The pdf is a density over the sphere: its integral is at most 1 (quadrature error 1e-3).
  EXPECT_LT(r.pdf_integral, 1.0 + 1e-3) << c.name << ": " << r.ToString();
}

INSTANTIATE_TEST_SUITE_P(Optics, SamplerChi2, ::testing::Range(0, static_cast<int>(Cases().size())),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return Cases()[info.param].name;
                         });

// Negative controls: the harness must reject a sampler paired with a slightly wrong pdf, or the
// passing cases above would prove nothing. Required: p < 1e-6 (far below any case's alpha).
TEST(SamplerChi2Power, RejectsTenPercentWrongRoughness) {
  for (MicrofacetModel m : {MicrofacetModel::kBeckmann, MicrofacetModel::kGgx}) {
    const MicrofacetDistribution d(m, 0.3, 0.3), wrong(m, 0.33, 0.33);
    const Vec3 wo = FromAngles(40, 0);
    testing::SphereChi2Options options;
    options.seed = 77;
    const testing::SphereChi2Outcome r = testing::RunSphereChi2(
        [&](Point2 u) { return std::optional(d.SampleVisibleNormal(wo, u)); },
        [&](const Vec3& wm) { return wrong.VisibleD(wo, wm); }, options);
    EXPECT_LT(r.chi2.p_value, 1e-6) << MicrofacetModelName(m) << ": " << r.ToString();
  }
}

TEST(SamplerChi2Power, RejectsVisibleNormalsOfAnotherDirection) {
  // Sampling the visible normals of wo at 30 degrees, tested against those of 40 degrees.
  const MicrofacetDistribution d(MicrofacetModel::kBeckmann, 0.3, 0.3);
  const Vec3 wo = FromAngles(30, 0), other = FromAngles(40, 0);
  testing::SphereChi2Options options;
  options.seed = 78;
  const testing::SphereChi2Outcome r =
      testing::RunSphereChi2([&](Point2 u) { return std::optional(d.SampleVisibleNormal(wo, u)); },
                             [&](const Vec3& wm) { return d.VisibleD(other, wm); }, options);
  EXPECT_LT(r.chi2.p_value, 1e-6) << r.ToString();
}

TEST(ConcentricDiskChi2, UniformOverArea) {
  // Cells of equal area: 40 rings equal in r^2 times 64 sectors; expected N / 2560 each.
  const int nr = 40, np = 64, n = 1000000;
  std::vector<double> observed(nr * np, 0.0), expected(nr * np, double(n) / (nr * np));
  Rng rng(999, 0, 0);
  for (int i = 0; i < n; ++i) {
    const Point2 p = SampleUniformDiskConcentric({rng.Uniform(), rng.Uniform()});
    const double r2 = p.x * p.x + p.y * p.y;
    const int ir = std::min(nr - 1, static_cast<int>(r2 * nr));
    const int ip = std::min(np - 1, static_cast<int>(AzimuthOf(p.x, p.y) / kTwoPi * np));
    observed[ir * np + ip] += 1;
  }
  const testing::Chi2Result r = testing::Chi2Test(observed, expected);
  EXPECT_GT(r.p_value, testing::SidakAlpha(0.01, FamilySize())) << r.ToString();
}

}  // namespace
}  // namespace weft
