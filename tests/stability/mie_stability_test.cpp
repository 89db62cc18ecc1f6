// Hard cases of the Mie solver. Each is checked against an analytic limit; every output must be
// finite with 0 <= Q_sca <= Q_ext, Q_abs >= 0, |g| <= 1 and a non-negative phase function
// (tests/fuzz/fuzz_checks.h CheckMieOutput, the same bounds the fuzzer checks). Termination: the
// series has Wiscombe's term count (bounded by x <= 2e4) and the continued fraction is capped,
// so every call is bounded; the solver is pure and single-threaded (1 and 2 threads: n/a).
#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>

#include "core/mie/mie.h"
#include "tests/fuzz/fuzz_checks.h"

namespace weft::stability {
namespace {

using cd = std::complex<double>;

const std::vector<double> kMus = {-1.0, -0.5, 0.0, 0.5, 0.9, 0.99, 0.9999, 1.0};

mie::MieAngular Solve(cd m, double x) {
  auto r = mie::ComputeAngular(m, x, kMus);
  EXPECT_TRUE(r.ok()) << m << " x=" << x << ": " << r.status().ToString();
  if (!r.ok()) return {};
  const Status st = fuzz::CheckMieOutput(m, x, kMus, *r);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return *r;
}

// Rayleigh limit, Bohren & Huffman (1983), eqs. 5.8 and 5.11:
//   Q_sca = 8/3 x^4 |(m^2 - 1)/(m^2 + 2)|^2,  Q_abs = 4 x Im((m^2 - 1)/(m^2 + 2)),
// with relative corrections O(|m|^2 x^2) (1e-10 here).
TEST(MieStability, TinySizeParameterMatchesRayleigh) {
  // x = 1e-6: Q_sca ~ 1e-24 sits 24 orders below Q_abs; the series must not lose it to cancellation.
  for (cd m : {cd(1.5, 0.0), cd(1.5, 0.01), cd(1.33, 1e-8), cd(1.5, 10.0), cd(0.5, 0.0)}) {
    const double x = 1e-6;
    const mie::MieAngular r = Solve(m, x);
    const cd a = (m * m - 1.0) / (m * m + 2.0);
    const double qsca = 8.0 / 3.0 * std::pow(x, 4) * std::norm(a);
    const double qabs = 4.0 * x * a.imag();
    EXPECT_NEAR(r.result.qsca, qsca, 1e-8 * qsca) << m;
    EXPECT_NEAR(r.result.qabs, qabs, 1e-8 * std::abs(qabs) + 1e-300) << m;
    // Rayleigh phase function 3/(16 pi) (1 + mu^2) and g -> 0.
    for (size_t i = 0; i < kMus.size(); ++i)
      EXPECT_NEAR(r.phase[i], 3.0 / (16.0 * M_PI) * (1 + kMus[i] * kMus[i]), 1e-8) << m << " mu=" << kMus[i];
    EXPECT_NEAR(r.result.g, 0.0, 1e-9) << m;
  }
}

TEST(MieStability, HugeSizeParameterApproachesExtinctionParadox) {
  // x = 2e4 (the validated maximum): ~2e4 terms, psi_n over a huge range of orders, and a
  // diffraction peak of width ~1/x. Q_ext -> 2 as x -> inf (van de Hulst 1957, sec. 8.22); the
  // correction is ~2 x^(-2/3) = 3e-3 (Nussenzveig & Wiscombe 1980), so |Q_ext - 2| < 0.01.
  for (cd m : {cd(1.33, 0.0), cd(1.5, 1e-3), cd(1.5, 10.0), cd(1.000001, 0.0)}) {
    const mie::MieAngular r = Solve(m, 2e4);
    if (std::abs(m - 1.0) > 1e-3) {
      EXPECT_NEAR(r.result.qext, 2.0, 0.01) << m;
    }
    EXPECT_GT(r.result.terms, 20000) << m;
  }
  // Non-absorbing: Q_abs exactly 0 and Q_sca = Q_ext.
  const mie::MieAngular w = Solve(cd(1.33, 0.0), 2e4);
  EXPECT_EQ(w.result.qabs, 0.0);
  EXPECT_EQ(w.result.qsca, w.result.qext);
  // Large water drops: g ~ 0.87 (Hansen & Travis 1974, fig. 12, n = 1.33, x -> inf).
  EXPECT_NEAR(w.result.g, 0.87, 0.03);
}

TEST(MieStability, IndexWithinOneMillionthOfOne) {
  // m = 1 +- 1e-6: a_n, b_n ~ (m - 1), so Q_sca ~ |m - 1|^2 ~ 1e-12 comes from differences of
  // nearly equal Bessel products. Rayleigh-Gans-Debye limit (van de Hulst 1957, ch. 7):
  // Q_sca / |m - 1|^2 tends to a function of x alone, with a relative correction O(|m - 1| x);
  // so Q(1 + 1e-6) / Q(1 + 1e-5) = 1e-2 to ~1e-4 at x <= 10. Also m -> 1 from below.
  for (double x : {0.1, 1.0, 10.0}) {
    for (double sign : {1.0, -1.0}) {
      const mie::MieAngular a = Solve(cd(1.0 + sign * 1e-6, 0.0), x);
      const mie::MieAngular b = Solve(cd(1.0 + sign * 1e-5, 0.0), x);
      EXPECT_NEAR(a.result.qsca / b.result.qsca, 1e-2, 1e-2 * 2e-4) << "x=" << x << " sign=" << sign;
      // g is continuous in m at m = 1 (RGD: g depends on x only).
      EXPECT_NEAR(a.result.g, b.result.g, 1e-4) << x;
      const mie::MieAngular one = Solve(cd(1.0, 0.0), x);
      EXPECT_EQ(one.result.qsca, 0.0);
      EXPECT_NEAR(one.result.g, a.result.g, 1e-5) << x;
    }
  }
}

TEST(MieStability, StronglyAbsorbingK10) {
  // k = 10 (metal-like): D_n(mx) grows like exp(2 k x) in upward recurrence, so only the downward
  // recurrence is stable; Q_abs from the Wronskian must stay >= 0 and below Q_ext.
  for (double x : {1e-3, 0.1, 1.0, 10.0, 100.0, 1000.0}) {
    const mie::MieAngular r = Solve(cd(1.5, 10.0), x);
    EXPECT_GT(r.result.qabs, 0.0) << x;
  }
  // Large strongly absorbing spheres reflect like a mirror of reflectance R_F averaged over the
  // sphere and absorb the rest: Q_ext -> 2, Q_abs -> 1 - <R>, 0 < Q_abs < 1.
  const mie::MieAngular big = Solve(cd(1.5, 10.0), 5000);
  EXPECT_NEAR(big.result.qext, 2.0, 0.02);
  EXPECT_GT(big.result.qabs, 0.0);
  EXPECT_LT(big.result.qabs, 1.0);
}

TEST(MieStability, OutOfRangeInputsNameTheArgument) {
  // x beyond 2e4, non-finite or non-positive x, negative k, n <= 0: clean errors naming x or m.
  struct Case {
    cd m;
    double x;
    const char* field;
  };
  for (const Case& c : {Case{cd(1.5, 0), 2.00001e4, "x"}, Case{cd(1.5, 0), 0.0, "x"},
                        Case{cd(1.5, 0), -1e-6, "x"}, Case{cd(1.5, 0), INFINITY, "x"},
                        Case{cd(1.5, 0), NAN, "x"}, Case{cd(1.5, -1e-12), 1.0, "m"},
                        Case{cd(0.0, 0.1), 1.0, "m"}, Case{cd(NAN, 0.0), 1.0, "m"},
                        Case{cd(1e4, 0), 1e4, "m"}}) {
    auto r = mie::Compute(c.m, c.x);
    ASSERT_FALSE(r.ok()) << c.m << " " << c.x;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind(std::string(c.field) + ": ", 0), 0u) << r.status().ToString();
  }
}

}  // namespace
}  // namespace weft::stability
