// Tests of the log-normal polydisperse averages (core/mie/lognormal.h): analytic Rayleigh
// moments, the monodisperse limit, an independent brute-force quadrature, quadrature convergence,
// normalisation of the mean phase function, and input validation.
#include "core/mie/lognormal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft::mie {
namespace {

using Complex = std::complex<double>;

::testing::AssertionResult RelNear(double a, double b, double rel) {
  if (std::fabs(a - b) <= rel * std::fabs(b)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " vs " << b << ": relative error "
                                       << std::fabs(a - b) / std::fabs(b) << " > " << rel;
}

PolydisperseResult Must(const LogNormal& d, Complex m, double lambda_nm, double n_host,
                        const std::vector<double>& mus, const PolydisperseOptions& o = {}) {
  auto r = ComputeLogNormal(d, m, lambda_nm, n_host, mus, o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : PolydisperseResult{};
}

TEST(LogNormalPdf, IntegratesToOneWithMedian) {
  const LogNormal d{0.3, 1.6};
  // Midpoint rule in ln r over +-10 s (the density is smooth: error far below the tolerance).
  const double s = std::log(1.6);
  double total = 0, below = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = std::log(0.3) - 10 * s + 20 * s * (i + 0.5) / n;
    const double r = std::exp(t);
    const double w = d.Pdf(r) * r * 20 * s / n;  // dr = r dt
    total += w;
    if (r < 0.3) below += w;
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_NEAR(below, 0.5, 1e-12);
}

// Rayleigh limit: with K = (m^2 - 1)/(m^2 + 2), k = 2 pi n_host / lambda,
//   C_sca = 8/3 pi k^4 |K|^2 r^6,  C_abs = 4 pi k Im(K) r^3   (Bohren & Huffman 1983, eqs. 5.8, 5.11),
// and the log-normal moments <r^p> = r_g^p exp(p^2 s^2 / 2). Relative corrections are O(x^2) at
// the effective size x_g exp(6 s^2) ~ 3e-4 here: tolerance 1e-6.
TEST(LogNormalRayleigh, MatchesAnalyticMoments) {
  const Complex m(1.5, 0.02);
  const double lambda_nm = 500, n_host = 1.33;
  const double k = kTwoPi * n_host / (lambda_nm * 1e-3);
  const LogNormal d{1e-4 / k, 1.5};  // x_g = 1e-4
  const double s = std::log(d.geometric_sd);
  const Complex K = (m * m - 1.0) / (m * m + 2.0);
  const std::vector<double> mus = {-1, -0.5, 0, 0.5, 1};
  const PolydisperseResult r = Must(d, m, lambda_nm, n_host, mus);
  const double rg = d.median_radius_um;
  const double r6 = std::pow(rg, 6) * std::exp(18 * s * s), r3 = std::pow(rg, 3) * std::exp(4.5 * s * s);
  EXPECT_TRUE(RelNear(r.csca_um2, 8.0 / 3.0 * kPi * std::pow(k, 4) * std::norm(K) * r6, 1e-6)) << r.ToString();
  EXPECT_TRUE(RelNear(r.cabs_um2, 4 * kPi * k * K.imag() * r3, 1e-6)) << r.ToString();
  EXPECT_EQ(r.cext_um2, r.csca_um2 + r.cabs_um2);
  EXPECT_NEAR(r.g, 0.0, 1e-6);
  for (size_t i = 0; i < mus.size(); ++i) {
    EXPECT_TRUE(RelNear(r.phase[i], 3 * (1 + mus[i] * mus[i]) / (16 * kPi), 1e-6)) << "mu " << mus[i];
  }
  EXPECT_LE(r.estimated_rel_error, PolydisperseOptions{}.rel_tolerance);
}

TEST(LogNormalLimits, MonodisperseIsTheSingleSphere) {
  const Complex m(1.2, 0.001);
  const double lambda_nm = 550, n_host = 1.557, r_um = 0.8;
  const double x = kTwoPi * n_host * r_um / (lambda_nm * 1e-3);
  const std::vector<double> mus = {-1, 0, 0.9, 1};
  auto single = ComputeAngular(m, x, mus);
  ASSERT_TRUE(single.ok());
  const double area = kPi * r_um * r_um;
  const PolydisperseResult r = Must({r_um, 1.0}, m, lambda_nm, n_host, mus);
  EXPECT_EQ(r.evaluations, 1);
  // x is formed in a different order here (a few ulps), amplified by d ln Q / d ln x <~ 30.
  EXPECT_TRUE(RelNear(r.csca_um2, single->result.qsca * area, 1e-13));
  EXPECT_TRUE(RelNear(r.cabs_um2, single->result.qabs * area, 1e-13));
  EXPECT_TRUE(RelNear(r.g, single->result.g, 1e-13));
  // A very narrow distribution: relative change O(s^2 C''/C) with s = ln 1.0001 = 1e-4 and
  // C'' / C at most ~x^2 = 250 in ln r: tolerance 1e-5.
  const PolydisperseResult narrow = Must({r_um, 1.0001}, m, lambda_nm, n_host, mus);
  EXPECT_TRUE(RelNear(narrow.csca_um2, single->result.qsca * area, 1e-5)) << narrow.ToString();
  EXPECT_TRUE(RelNear(narrow.cabs_um2, single->result.qabs * area, 1e-5)) << narrow.ToString();
  for (size_t i = 0; i < mus.size(); ++i) EXPECT_TRUE(RelNear(narrow.phase[i], single->phase[i], 1e-4)) << mus[i];
}

// An independent quadrature: a plain midpoint rule in ln r with 40000 cells over
// [-10 s, 10 s + 6 s^2], a different rule, range and node set from the library's.
TEST(LogNormalQuadrature, AgreesWithBruteForceMidpoint) {
  const Complex m(1.33, 1e-3);  // water-like, slightly absorbing
  const double lambda_nm = 600, n_host = 1.0;
  const LogNormal d{0.5, 1.3};  // x_g ~ 5.2, resonance ripple visible in Q(x)
  const double k = kTwoPi * n_host / (lambda_nm * 1e-3);
  const std::vector<double> mus = {-1, 0, 0.5, 1};
  const PolydisperseResult r = Must(d, m, lambda_nm, n_host, mus, {.rel_tolerance = 1e-9, .phase_tolerance = 1e-9});
  const double s = std::log(d.geometric_sd);
  const double lo = std::log(d.median_radius_um) - 10 * s, hi = std::log(d.median_radius_um) + 10 * s + 6 * s * s;
  const int cells = 40000;
  double csca = 0, cabs = 0, cg = 0;
  std::vector<double> cp(mus.size(), 0.0);
  for (int i = 0; i < cells; ++i) {
    const double t = lo + (hi - lo) * (i + 0.5) / cells;
    const double radius = std::exp(t);
    const double w = std::exp(-0.5 * Sqr((t - std::log(d.median_radius_um)) / s)) / (s * std::sqrt(kTwoPi)) *
                     (hi - lo) / cells * kPi * radius * radius;
    auto c = ComputeCoefficients(m, k * radius);
    ASSERT_TRUE(c.ok());
    csca += w * c->result.qsca;
    cabs += w * c->result.qabs;
    cg += w * c->result.qsca * c->result.g;
    for (size_t j = 0; j < mus.size(); ++j) cp[j] += w * c->result.qsca * c->Phase(mus[j]);
  }
  // Both rules are spectrally accurate here; the midpoint sum's own error is far below 1e-8.
  EXPECT_TRUE(RelNear(r.csca_um2, csca, 1e-7)) << r.ToString();
  EXPECT_TRUE(RelNear(r.cabs_um2, cabs, 1e-7)) << r.ToString();
  EXPECT_NEAR(r.g, cg / csca, 1e-7);
  for (size_t j = 0; j < mus.size(); ++j) EXPECT_TRUE(RelNear(r.phase[j], cp[j] / csca, 1e-7)) << mus[j];
}

TEST(LogNormalPhase, MeanPhaseIsNormalisedWithMeanCosineG) {
  // Gauss-Legendre on mu is enough for x_g ~ 3 (smooth phase function).
  const int n = 96;
  std::vector<double> mus(n), w(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    mus[i] = z;
    w[i] = 2 / ((1 - z * z) * dp * dp);
  }
  const PolydisperseResult r = Must({0.2, 1.4}, {0.64, 0.0}, 450, 1.557, mus, {.rel_tolerance = 1e-9, .phase_tolerance = 1e-9});
  double norm = 0, mean = 0;
  for (int i = 0; i < n; ++i) {
    norm += kTwoPi * w[i] * r.phase[i];
    mean += kTwoPi * w[i] * mus[i] * r.phase[i];
  }
  EXPECT_NEAR(norm, 1.0, 1e-8);
  EXPECT_NEAR(mean, r.g, 1e-8);
}

TEST(LogNormalValidation, BadInputNamesTheField) {
  const std::vector<double> mus = {0.0};
  struct Bad {
    LogNormal d;
    Complex m;
    double lambda, n_host;
    const char* field;
  } bad[] = {{{0.0, 1.5}, {1.5, 0}, 500, 1.5, "dist.median_radius_um:"},
             {{-1, 1.5}, {1.5, 0}, 500, 1.5, "dist.median_radius_um:"},
             {{0.1, 0.9}, {1.5, 0}, 500, 1.5, "dist.geometric_sd:"},
             {{0.1, NAN}, {1.5, 0}, 500, 1.5, "dist.geometric_sd:"},
             {{0.1, 1.5}, {1.5, 0}, 0, 1.5, "wavelength_nm:"},
             {{0.1, 1.5}, {1.5, 0}, 500, -1, "n_host:"},
             {{0.1, 1.5}, {1.5, -0.1}, 500, 1.5, "m:"},
             {{500, 3.0}, {1.5, 0}, 500, 1.5, "dist:"}};  // reaches x > 2e4
  for (const Bad& b : bad) {
    auto r = ComputeLogNormal(b.d, b.m, b.lambda, b.n_host, mus);
    ASSERT_FALSE(r.ok()) << b.d.ToString();
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind(b.field, 0), 0u) << r.status().message();
  }
  auto mu_bad = ComputeLogNormal({0.1, 1.5}, {1.5, 0}, 500, 1.5, {2.0});
  ASSERT_FALSE(mu_bad.ok());
  EXPECT_EQ(mu_bad.status().message().rfind("mus[0]:", 0), 0u);
  // Not converging within max_level is reported, never returned as an answer.
  auto capped = ComputeLogNormal({2.0, 1.15}, {1.5, 0}, 550, 1.557, mus,
                                 {.rel_tolerance = 1e-12, .phase_tolerance = 1e-12, .min_level = 0, .max_level = 1});
  ASSERT_FALSE(capped.ok());
  EXPECT_EQ(capped.status().code(), StatusCode::kResourceExhausted);
}

TEST(LogNormalLimits, NoParticleIndexGivesZeroCrossSections) {
  const PolydisperseResult r = Must({0.3, 1.3}, {1.0, 0.0}, 500, 1.5, {-1.0, 1.0});
  EXPECT_EQ(r.csca_um2, 0.0);
  EXPECT_EQ(r.cext_um2, 0.0);
  EXPECT_TRUE(std::isfinite(r.g));
  EXPECT_GT(r.phase[1], r.phase[0]);
}

}  // namespace
}  // namespace weft::mie

namespace weft::mie {
namespace {

// Regression: a distribution whose 8-sigma tail is clipped at x = 2e4 used to evaluate its end
// node at x = 20000.000000000015 (exp(log(2e4 / k)) * k rounds up) and was rejected by its own
// clip. Reported by the medium module: r_med 0.3 um, sigma_g 2, 650 nm, host 1.557.
TEST(LogNormalLimits, ClippedTopNodeStaysInsideTheMieDomain) {
  LogNormal d;
  d.median_radius_um = 0.3;
  d.geometric_sd = 2.0;
  const double n_host = 1.557, lambda_nm = 650;
  auto r = ComputeLogNormal(d, {1.2, 0.01}, lambda_nm, n_host, {1.0, 0.0, -1.0});
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const double k_host = 2 * kPi * n_host / (lambda_nm * 1e-3);
  EXPECT_LE(k_host * r->r_max_um, 2e4);
  EXPECT_GT(k_host * r->r_max_um, 2e4 * (1 - 1e-12));  // it was clipped, not shrunk
  EXPECT_TRUE(std::isfinite(r->csca_um2) && r->csca_um2 > 0);
}

}  // namespace
}  // namespace weft::mie
