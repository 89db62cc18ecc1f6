// Isotropic and Henyey-Greenstein phase functions: normalisation, Pdf == Eval, sampled mean cosine
// equals g (4 standard errors, fixed seeds), chi-square of 1e6 samples against the analytic CDF on
// bins that resolve forward and backward peaks (g up to +-0.999).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/phase.h"
#include "tests/medium/phase_test_util.h"

namespace weft {
namespace {

// Analytic HG CDF in cos theta, P(mu' <= mu), written with (1 - g)^2 + 2 g (1 - mu) so that it keeps
// its digits near mu = 1 for g -> 1 (Henyey & Greenstein 1941; the CDF follows by integration).
double HgCdf(double g, double mu) {
  if (g == 0) return 0.5 * (1 + mu);
  const double d = Sqr(1 - g) + 2 * g * (1 - mu);
  return (1 - g * g) / (2 * g) * (1 / std::sqrt(d) - 1 / (1 + g));
}

constexpr int kSamples = 1000000;
constexpr double kKSigma = 4.0;
const double kAlpha = testing::SidakAlpha(0.01, 8);  // 8 chi-square tests in this file

TEST(IsotropicPhase, NormalisedAndSampledUniformly) {
  IsotropicPhase p;
  EXPECT_NEAR(testing::IntegrateOverSphere([&](double mu) { return p.Eval(mu); }), 1.0, 1e-12);
  EXPECT_EQ(p.Pdf(0.3), p.Eval(0.3));
  const auto c = testing::CheckSampler(p, [](double mu) { return 0.5 * (1 + mu); },
                                       testing::PeakResolvingEdges(), kSamples, 11);
  EXPECT_GT(c.chi2.p_value, kAlpha) << c.chi2.ToString();
  EXPECT_NEAR(c.mean, 0.0, kKSigma * c.stderr_mean);
  EXPECT_EQ(p.SampleCosTheta(0.0), 1.0);
  EXPECT_EQ(p.SampleCosTheta(0.5), 0.0);
}

class HgTest : public ::testing::TestWithParam<double> {};

TEST_P(HgTest, IntegratesToOne) {
  HenyeyGreensteinPhase p(GetParam());
  EXPECT_NEAR(testing::IntegrateOverSphere([&](double mu) { return p.Eval(mu); }), 1.0, 1e-9)
      << p.ToString();
}

TEST_P(HgTest, PdfEqualsEvalAndMeanCosineIsG) {
  const double g = GetParam();
  HenyeyGreensteinPhase p(g);
  for (double mu : {-1.0, -0.3, 0.0, 0.7, 0.999999, 1.0}) EXPECT_EQ(p.Pdf(mu), p.Eval(mu));
  const double mean = testing::IntegrateOverSphere([&](double mu) { return mu * p.Eval(mu); });
  EXPECT_NEAR(mean, g, 1e-9);
  EXPECT_EQ(p.MeanCosine(), g);
}

TEST_P(HgTest, SamplesMatchAnalyticCdfAndMeanCosine) {
  const double g = GetParam();
  HenyeyGreensteinPhase p(g);
  const auto c = testing::CheckSampler(p, [g](double mu) { return HgCdf(g, mu); },
                                       testing::PeakResolvingEdges(), kSamples, 1234);
  EXPECT_GT(c.chi2.p_value, kAlpha) << p.ToString() << " " << c.chi2.ToString();
  EXPECT_NEAR(c.mean, g, kKSigma * c.stderr_mean) << p.ToString();
}

TEST_P(HgTest, InverseCdfRoundTrips) {
  const double g = GetParam();
  HenyeyGreensteinPhase p(g);
  for (int i = 0; i <= 1000; ++i) {
    const double u = i / 1000.0;
    const double mu = p.SampleCosTheta(u);
    ASSERT_GE(mu, -1.0);
    ASSERT_LE(mu, 1.0);
    EXPECT_NEAR(HgCdf(g, mu), u, 1e-9) << "g=" << g << " u=" << u;
  }
}

INSTANTIATE_TEST_SUITE_P(G, HgTest, ::testing::Values(0.0, 0.3, -0.7, 0.9, 0.999, -0.999));

TEST(HenyeyGreensteinPhase, ChiSquareDetectsAWrongG) {
  // The check above can fail: samples of g = 0.9 against the CDF of g = 0.89.
  HenyeyGreensteinPhase p(0.9);
  const auto c = testing::CheckSampler(p, [](double mu) { return HgCdf(0.89, mu); },
                                       testing::PeakResolvingEdges(), kSamples, 99);
  EXPECT_LT(c.chi2.p_value, 1e-10) << c.chi2.ToString();
}

TEST(HenyeyGreensteinPhase, TinyGDoesNotCancel) {
  // The textbook inverse (1 + g^2 - s^2) / (2g) loses all digits at g = 1e-10; ours tends to 2u - 1.
  HenyeyGreensteinPhase p(1e-10);
  for (double u : {0.0, 0.1, 0.5, 0.9, 0.999999}) {
    EXPECT_NEAR(p.SampleCosTheta(u), 2 * u - 1, 1e-9) << u;
  }
  // And it is monotone in u for a strong peak (a sampler must be an increasing map).
  HenyeyGreensteinPhase q(0.999);
  double prev = -1.0;
  for (int i = 0; i <= 100000; ++i) {
    const double mu = q.SampleCosTheta(i / 100000.0);
    ASSERT_GE(mu, prev) << i;
    prev = mu;
  }
}

}  // namespace
}  // namespace weft
