// Tabulated phase functions: the table matches its source (integral and g to the requested 1e-4,
// CDF to a few 1e-4), the table's own density is sampled exactly (chi-square of 1e6 samples on
// peak-resolving bins, g up to 0.999), Pdf == Eval, inverse-CDF round trips, and input errors that
// name the field.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/phase.h"
#include "core/medium/tabulated_phase.h"
#include "tests/medium/phase_test_util.h"

namespace weft {
namespace {

double HgCdf(double g, double mu) {
  if (g == 0) return 0.5 * (1 + mu);
  const double d = Sqr(1 - g) + 2 * g * (1 - mu);
  return (1 - g * g) / (2 * g) * (1 / std::sqrt(d) - 1 / (1 + g));
}

constexpr int kSamples = 1000000;
constexpr double kKSigma = 4.0;
const double kAlpha = testing::SidakAlpha(0.01, 6);  // chi-square tests in this file

TabulatedPhase TabulateHg(double g, TabulationReport* report = nullptr) {
  HenyeyGreensteinPhase hg(g);
  auto t = TabulatedPhase::FromScalarFunction([&](double mu) { return hg.Eval(mu); }, {}, report);
  EXPECT_TRUE(t.ok()) << t.status().ToString();
  return *t;
}

class TabulatedHgTest : public ::testing::TestWithParam<double> {};

TEST_P(TabulatedHgTest, MatchesSourceIntegralGAndCdf) {
  const double g = GetParam();
  TabulationReport rep;
  const TabulatedPhase t = TabulateHg(g, &rep);
  // HG is normalised, so the source integral of the table before normalisation must be 1.
  EXPECT_NEAR(rep.source_integral, 1.0, 1e-4) << rep.ToString();
  EXPECT_LE(rep.estimated_error, 1e-4) << rep.ToString();
  EXPECT_NEAR(t.MeanCosine(), g, 1e-4) << t.ToString() << " " << rep.ToString();
  double worst = 0;
  for (double mu : testing::PeakResolvingEdges()) worst = std::max(worst, std::fabs(t.Cdf(mu) - HgCdf(g, mu)));
  EXPECT_LT(worst, 3e-4) << t.ToString();
  EXPECT_LT(rep.nodes, 20000) << rep.ToString();
}

TEST_P(TabulatedHgTest, IntegratesToOneAndPdfEqualsEval) {
  const TabulatedPhase t = TabulateHg(GetParam());
  // Two-point Gauss-Legendre on every table interval (exact for the linear pieces) through Eval.
  double i0 = 0, i1 = 0;
  const auto& mus = t.mus();
  for (size_t i = 0; i + 1 < mus.size(); ++i) {
    const double c = 0.5 * (mus[i] + mus[i + 1]), h = 0.5 * (mus[i + 1] - mus[i]);
    for (double x : {c - h / std::sqrt(3.0), c + h / std::sqrt(3.0)}) {
      i0 += h * t.Eval(x);
      i1 += h * x * t.Eval(x);
    }
  }
  EXPECT_NEAR(2 * M_PI * i0, 1.0, 1e-12);
  EXPECT_NEAR(2 * M_PI * i1, t.MeanCosine(), 1e-9);
  // A quadrature that knows nothing of the nodes (its own error on ~1e4 kinks is ~1e-8).
  EXPECT_NEAR(testing::IntegrateOverSphere([&](double mu) { return t.Eval(mu); }), 1.0, 1e-7);
  for (double mu : testing::PeakResolvingEdges()) ASSERT_EQ(t.Pdf(mu), t.Eval(mu));
}

TEST_P(TabulatedHgTest, SamplesFollowTheTableExactly) {
  const TabulatedPhase t = TabulateHg(GetParam());
  const auto c = testing::CheckSampler(t, [&](double mu) { return t.Cdf(mu); },
                                       testing::PeakResolvingEdges(), kSamples, 77);
  EXPECT_GT(c.chi2.p_value, kAlpha) << t.ToString() << " " << c.chi2.ToString();
  EXPECT_NEAR(c.mean, t.MeanCosine(), kKSigma * c.stderr_mean) << t.ToString();
}

TEST_P(TabulatedHgTest, InverseCdfRoundTrips) {
  const TabulatedPhase t = TabulateHg(GetParam());
  for (int i = 0; i < 2000; ++i) {
    const double u = i / 2000.0;
    const double mu = t.SampleCosTheta(u);
    ASSERT_GE(mu, -1.0);
    ASSERT_LE(mu, 1.0);
    // Rounding mu to a double moves the CDF by up to density * ulp(mu).
    const double ulp = std::nextafter(mu, 2.0) - mu;
    EXPECT_NEAR(t.Cdf(mu), u, 1e-13 + 2 * M_PI * t.Eval(mu) * ulp) << u;
  }
  for (double mu : testing::PeakResolvingEdges()) {
    if (mu == 1.0) continue;  // Cdf(1) = 1 is outside the sampler's range [0, 1)
    EXPECT_NEAR(t.SampleCosTheta(t.Cdf(mu)), mu, 1e-9 + 1e-7 * (1 - mu)) << mu;
  }
}

INSTANTIATE_TEST_SUITE_P(G, TabulatedHgTest, ::testing::Values(0.0, 0.5, -0.6, 0.9, 0.999));

TEST(TabulatedPhase, ZeroRegionsAreNeverSampledAndEvalToZero) {
  // p proportional to max(mu, 0): nothing backwards.
  auto t = TabulatedPhase::FromScalarFunction([](double mu) { return std::max(mu, 0.0); });
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->Eval(-0.5), 0.0);
  EXPECT_NEAR(t->Eval(0.5), 0.5 / M_PI, 1e-6);  // normalised: 2 pi * int_0^1 c mu dmu = 1 -> c = 1/pi
  EXPECT_NEAR(t->MeanCosine(), 2.0 / 3.0, 1e-6);
  Rng rng(3, 0, 0);
  for (int i = 0; i < 100000; ++i) ASSERT_GE(t->SampleCosTheta(rng.Uniform()), 0.0);
  const auto c = testing::CheckSampler(*t, [](double mu) { return mu <= 0 ? 0.0 : mu * mu; },
                                       testing::PeakResolvingEdges(), kSamples, 5);
  EXPECT_GT(c.chi2.p_value, kAlpha) << c.chi2.ToString();
}

TEST(TabulatedPhase, OutsideTheDomainIsZero) {
  auto t = TabulatedPhase::FromSamples({-1.0, 1.0}, {1.0, 1.0});
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t->Eval(0.2), 1 / (4 * M_PI), 1e-15);
  EXPECT_EQ(t->Eval(1.0000001), 0.0);
  EXPECT_EQ(t->Eval(-1.5), 0.0);
  EXPECT_EQ(t->Eval(std::nan("")), 0.0);
  EXPECT_EQ(t->Cdf(-2.0), 0.0);
  EXPECT_EQ(t->Cdf(2.0), 1.0);
  EXPECT_EQ(t->MeanCosine(), 0.0);
}

TEST(TabulatedPhase, LinearDensityIsSampledByTheQuadraticInverse) {
  // Two nodes, p rising linearly from 0 at mu = -1: CDF = ((1 + mu) / 2)^2 exactly.
  auto t = TabulatedPhase::FromSamples({-1.0, 1.0}, {0.0, 3.0});
  ASSERT_TRUE(t.ok());
  for (double u : {0.0, 0.01, 0.25, 0.5, 0.99}) EXPECT_NEAR(t->SampleCosTheta(u), 2 * std::sqrt(u) - 1, 1e-15);
  EXPECT_NEAR(t->MeanCosine(), 1.0 / 3.0, 1e-15);
}

TEST(TabulatedPhase, FromSamplesNamesTheBadField) {
  auto a = TabulatedPhase::FromSamples({-1.0, 0.5, 0.5, 1.0}, {1, 1, 1, 1}, "medium.phase");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("medium.phase.mu[2]"), std::string::npos) << a.status().ToString();
  auto b = TabulatedPhase::FromSamples({-1.0, 1.0}, {1.0, -2.0});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("phase.values[1]: must be finite and >= 0, got -2"), std::string::npos)
      << b.status().ToString();
  EXPECT_FALSE(TabulatedPhase::FromSamples({-1.0, 0.9}, {1.0, 1.0}).ok());
  EXPECT_FALSE(TabulatedPhase::FromSamples({-1.0, 1.0}, {0.0, 0.0}).ok());
  EXPECT_FALSE(TabulatedPhase::FromSamples({-1.0, 1.0}, {1.0}).ok());
}

TEST(TabulatedPhase, FromFunctionRejectsBadSourcesAndOptions) {
  auto neg = TabulatedPhase::FromScalarFunction([](double mu) { return mu; });
  ASSERT_FALSE(neg.ok());
  EXPECT_EQ(neg.status().code(), StatusCode::kInvalidArgument);
  auto nan = TabulatedPhase::FromScalarFunction([](double mu) { return mu > 0.5 ? std::nan("") : 1.0; });
  EXPECT_FALSE(nan.ok());
  TabulationOptions bad;
  bad.tolerance = 0;
  auto tol = TabulatedPhase::FromScalarFunction([](double) { return 1.0; }, bad);
  ASSERT_FALSE(tol.ok());
  EXPECT_NE(tol.status().message().find("tabulation.tolerance"), std::string::npos);
  // A peak too narrow for the node budget is reported, not silently under-resolved.
  TabulationOptions tight;
  tight.max_nodes = 800;
  HenyeyGreensteinPhase hg(0.999);
  auto small = TabulatedPhase::FromScalarFunction([&](double mu) { return hg.Eval(mu); }, tight);
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.status().code(), StatusCode::kResourceExhausted) << small.status().ToString();
}

TEST(TabulatedPhase, BatchesAreUsedForRefinement) {
  HenyeyGreensteinPhase hg(0.9);
  long long calls = 0;
  TabulationReport rep;
  auto t = TabulatedPhase::FromFunction(
      [&](const std::vector<double>& mus, std::vector<double>* v) {
        calls += 1;
        v->resize(mus.size());
        for (size_t i = 0; i < mus.size(); ++i) (*v)[i] = 7.0 * hg.Eval(mus[i]);  // any scale
        return Status::Ok();
      },
      {}, &rep);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(calls, rep.batches);
  EXPECT_LE(rep.batches, 40) << rep.ToString();
  EXPECT_NEAR(rep.source_integral, 7.0, 7e-4);
  EXPECT_NEAR(t->Eval(0.3), hg.Eval(0.3), 1e-3 * hg.Eval(0.3));
}

}  // namespace
}  // namespace weft
