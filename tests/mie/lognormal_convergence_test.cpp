// Convergence of the log-normal quadrature (core/mie/lognormal.h) for resonant size ranges:
// geometric with absorption, slow but bounded without. Labelled slow (a few seconds each).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "core/base/math.h"
#include "core/mie/lognormal.h"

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

TEST(LogNormalQuadrature, ConvergesGeometricallyWithAbsorption) {
  // x_g ~ 33 with many resonances under the distribution, damped by k = 1e-3.
  const Complex m(1.5, 1e-3);
  const LogNormal d{2.0, 1.15};
  const std::vector<double> mus = {-1, -0.5, 0, 0.5, 0.9, 1};
  const PolydisperseResult loose = Must(d, m, 550, 1.557, mus, {.rel_tolerance = 1e-3, .phase_tolerance = 1e-3});
  const PolydisperseResult tight = Must(d, m, 550, 1.557, mus, {.rel_tolerance = 1e-10, .phase_tolerance = 1e-9});
  EXPECT_LE(loose.estimated_rel_error, 1e-3);
  EXPECT_LE(tight.estimated_rel_error, 1e-10);
  EXPECT_LE(tight.estimated_phase_error, 1e-9);
  EXPECT_GT(tight.level, loose.level);
  // Converging geometrically, the doubling estimate is conservative: the loose answer is within
  // its tolerance of the tight one.
  EXPECT_TRUE(RelNear(loose.csca_um2, tight.csca_um2, 1e-3));
  EXPECT_TRUE(RelNear(loose.cext_um2, tight.cext_um2, 1e-3));
  EXPECT_TRUE(RelNear(loose.cabs_um2, tight.cabs_um2, 1e-3 * tight.cext_um2 / tight.cabs_um2));
  EXPECT_NEAR(loose.g, tight.g, 1e-3);
  for (size_t i = 0; i < mus.size(); ++i) {
    EXPECT_NEAR(loose.phase[i], tight.phase[i], 1e-3 * std::max(tight.phase[i], 1 / kFourPi)) << mus[i];
  }
}

TEST(LogNormalQuadrature, NonAbsorbingResonancesConvergeSlowlyButDo) {
  // k = 0, x up to ~120: resonances narrower than any grid (lognormal.h, "Known limit"). The
  // defaults still converge; against the finest level allowed (14, 131073 nodes) the answer is
  // within a few times the tolerances, the factor the header warns about (5x here).
  const Complex m(1.5, 0.0);
  const LogNormal d{2.0, 1.15};
  const std::vector<double> mus = {-1, 0, 0.9, 1};
  const PolydisperseResult def = Must(d, m, 550, 1.557, mus);
  const PolydisperseResult fine = Must(d, m, 550, 1.557, mus, {.rel_tolerance = 0.1, .phase_tolerance = 0.1, .min_level = 14});
  EXPECT_EQ(fine.level, 14);
  const PolydisperseOptions o;
  EXPECT_TRUE(RelNear(def.csca_um2, fine.csca_um2, 5 * o.rel_tolerance)) << def.ToString();
  EXPECT_NEAR(def.g, fine.g, 5 * o.rel_tolerance);
  for (size_t i = 0; i < mus.size(); ++i) {
    EXPECT_NEAR(def.phase[i], fine.phase[i], 5 * o.phase_tolerance * std::max(fine.phase[i], 1 / kFourPi)) << mus[i];
  }
  EXPECT_EQ(def.cabs_um2, 0.0);
}

}  // namespace
}  // namespace weft::mie
