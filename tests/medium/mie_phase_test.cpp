// Tabulated Mie phase functions (core/medium/mie_phase.h): tables match the Mie series (integral,
// g to 1e-4; CDF against an independent dense quadrature of the Mie phase function), and strongly
// forward-peaked tables (m = 1.01, x = 300: g = 0.9994) are sampled exactly (chi-square of 1e6
// samples on bins log-spaced in 1 - mu down to 1e-12, 4-sigma mean).
#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/mie_phase.h"
#include "core/mie/lognormal.h"
#include "core/mie/mie.h"
#include "tests/medium/phase_test_util.h"

namespace weft {
namespace {

struct MieCase {
  double n, k, x;
};

// P(cos theta <= mu) of the Mie phase function by composite Simpson in theta (independent of the
// table's nodes): 2 pi * integral p(cos t) sin t dt from t = acos(mu) to pi.
std::vector<double> DenseMieCdf(std::complex<double> m, double x, const std::vector<double>& edges) {
  const int n = 200000;  // theta intervals (even); lobes of width ~pi/x get >= 600 points each
  std::vector<double> mus(n + 1);
  for (int i = 0; i <= n; ++i) mus[i] = std::cos(M_PI * i / n);
  const auto ang = mie::ComputeAngular(m, x, mus);
  EXPECT_TRUE(ang.ok());
  // Cumulative from theta = pi (mu = -1) downwards in theta index, by trapezoid on the fine grid.
  std::vector<double> cum(n + 1, 0.0);  // cum[i] = P(theta >= theta_i)
  const double h = M_PI / n;
  for (int i = n - 1; i >= 0; --i) {
    const double f0 = ang->phase[i] * std::sin(M_PI * i / n), f1 = ang->phase[i + 1] * std::sin(M_PI * (i + 1) / n);
    cum[i] = cum[i + 1] + 2 * M_PI * h * 0.5 * (f0 + f1);
  }
  std::vector<double> out;
  for (double mu : edges) {
    const double t = std::acos(std::max(-1.0, std::min(1.0, mu))) / h;
    const int i = std::min(n - 1, static_cast<int>(t));
    const double f = t - i;
    out.push_back((1 - f) * cum[i] + f * cum[i + 1]);
  }
  return out;
}

class MiePhaseTest : public ::testing::TestWithParam<MieCase> {};

TEST_P(MiePhaseTest, MatchesTheMieSeries) {
  const MieCase c = GetParam();
  const std::complex<double> m(c.n, c.k);
  TabulationReport rep;
  auto t = TabulateMiePhase(m, c.x, {}, &rep);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  const auto q = mie::Compute(m, c.x);
  ASSERT_TRUE(q.ok());
  // The Mie phase function is normalised, so the table's raw integral must be 1.
  EXPECT_NEAR(rep.source_integral, 1.0, 1e-4) << rep.ToString();
  EXPECT_NEAR(t->MeanCosine(), q->g, 1e-4) << t->ToString();
  const std::vector<double> edges = testing::PeakResolvingEdges();
  const std::vector<double> dense = DenseMieCdf(m, c.x, edges);
  double worst = 0;
  for (size_t i = 0; i < edges.size(); ++i) worst = std::max(worst, std::fabs(t->Cdf(edges[i]) - dense[i]));
  EXPECT_LT(worst, 3e-4) << t->ToString();
}

INSTANTIATE_TEST_SUITE_P(Spheres, MiePhaseTest,
                         ::testing::Values(MieCase{1.33, 0.0, 0.1},    // Rayleigh-like
                                           MieCase{1.5, 0.0, 5.2128},  // Bohren & Huffman's size
                                           MieCase{0.64, 0.0, 20.0},   // air bubble in a fibre
                                           MieCase{1.5, 1.0, 10.0},    // strongly absorbing
                                           MieCase{1.01, 0.0, 300.0}));  // g = 0.9994

TEST(MiePhase, ForwardPeakedTableSamplesExactly) {
  auto t = TabulateMiePhase({1.01, 0.0}, 300.0);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_GT(t->MeanCosine(), 0.999);
  const auto c = testing::CheckSampler(*t, [&](double mu) { return t->Cdf(mu); },
                                       testing::PeakResolvingEdges(), 1000000, 2024);
  EXPECT_GT(c.chi2.p_value, 1e-3) << c.chi2.ToString();
  EXPECT_NEAR(c.mean, t->MeanCosine(), 4 * c.stderr_mean);
}

TEST(MiePhase, LogNormalTableMatchesTheMieModule) {
  mie::LogNormal dist;
  dist.median_radius_um = 0.4;
  dist.geometric_sd = 1.5;
  auto t = TabulateLogNormalMiePhase({1.53 / 1.557, 0.0}, 0.4, 1.5, 550, 1.557);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  auto ref = mie::ComputeLogNormal(dist, {1.53 / 1.557, 0.0}, 550, 1.557, {0.0, 0.5});
  ASSERT_TRUE(ref.ok());
  EXPECT_NEAR(t->MeanCosine(), ref->g, 1e-4);
  EXPECT_NEAR(t->Eval(0.0), ref->phase[0], 2e-3 * ref->phase[0]);
  EXPECT_NEAR(t->Eval(0.5), ref->phase[1], 2e-3 * ref->phase[1]);
}

TEST(MiePhase, RejectsBadInput) {
  EXPECT_EQ(TabulateMiePhase({1.5, 0.0}, -1.0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(TabulateMiePhase({1.5, -0.1}, 1.0).status().code(), StatusCode::kInvalidArgument);
  auto s = TabulateLogNormalMiePhase({1.5, 0.0}, 0.4, 0.9, 550, 1.557);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("lognormal.particles[0].log_normal.sigma_g"), std::string::npos)
      << s.status().ToString();
}

}  // namespace
}  // namespace weft
