// Tests of core/mie/mie.h against published reference values, an independent 50-digit
// evaluation, analytic limits and invariants. Each block cites its source.
//
// Sign convention: we use m = n + ik (k >= 0 absorbs, exp(-i omega t)); MIEV0 and Du print
// m = n - ik. Efficiencies and g do not depend on the convention; S1, S2 are complex conjugates.
#include "core/mie/mie.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "core/base/math.h"

namespace weft::mie {
namespace {

using Complex = std::complex<double>;

MieResult Must(Complex m, double x) {
  auto r = Compute(m, x);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : MieResult{};
}

MieCoefficients MustCoefficients(Complex m, double x) {
  auto r = ComputeCoefficients(m, x);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return r.ok() ? *r : MieCoefficients{};
}

// |a - b| <= rel * |b|.
::testing::AssertionResult RelNear(double a, double b, double rel) {
  if (std::fabs(a - b) <= rel * std::fabs(b)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << a << " vs " << b << ": relative error "
                                       << std::fabs(a - b) / std::fabs(b) << " > " << rel;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n, Golub-Welsch not needed).
void GaussLegendre(int n, std::vector<double>* x, std::vector<double>* w) {
  x->resize(n);
  w->resize(n);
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
    (*x)[i] = z;
    (*w)[i] = 2 / ((1 - z * z) * dp * dp);
  }
}

// 2 pi integral of f(cos theta) sin theta dtheta over [0, pi] by composite Gauss-Legendre in
// theta (panels narrow enough for a forward peak of width ~1/x).
template <typename F>
double SphereIntegral(F f, int panels) {
  std::vector<double> gx, gw;
  GaussLegendre(16, &gx, &gw);
  double sum = 0;
  const double h = kPi / panels;
  for (int p = 0; p < panels; ++p) {
    for (size_t i = 0; i < gx.size(); ++i) {
      const double th = h * (p + 0.5 * (gx[i] + 1));
      sum += 0.5 * h * gw[i] * f(std::cos(th)) * std::sin(th);
    }
  }
  return kTwoPi * sum;
}

// ---------------------------------------------------------------------------------------------
// Hong Du, "Mie-scattering calculation", Appl. Opt. 43(9), 1951-1956 (2004), Table 1: Q_ext and
// Q_sca to 7 significant digits (cases a-m). Tolerance: half a unit in the 7th digit, i.e.
// 5e-7 relative at most (a few of the entries carry 8 digits; the bound still holds).
struct DuCase {
  char label;
  double x;
  Complex m;
  double qext, qsca;
};
const DuCase kDu[] = {
    {'a', 0.099, {0.75, 0}, 7.417859e-06, 7.417859e-06},
    {'b', 0.101, {0.75, 0}, 8.033538e-06, 8.033538e-06},
    {'c', 10, {0.75, 0}, 2.232265, 2.232265},
    {'d', 1000, {0.75, 0}, 1.997908, 1.997908},
    {'e', 100, {1.33, 1e-5}, 2.101321, 2.096594},
    {'f', 10000, {1.33, 1e-5}, 2.004089, 1.723857},
    {'g', 0.055, {1.5, 1}, 0.10149104, 1.131687e-05},
    {'h', 0.056, {1.5, 1}, 0.1033467, 1.216311e-05},
    {'i', 100, {1.5, 1}, 2.097502, 1.283697},
    {'j', 10000, {1.5, 1}, 2.004368, 1.236574},
    {'k', 1, {10, 10}, 2.532993, 2.049405},
    {'l', 100, {10, 10}, 2.071124, 1.836785},
    {'m', 10000, {10, 10}, 2.005914, 1.795393},
};

TEST(MieDu2004, Table1) {
  for (const DuCase& c : kDu) {
    SCOPED_TRACE(std::string("Du 2004 case ") + c.label);
    const MieResult r = Must(c.m, c.x);
    EXPECT_TRUE(RelNear(r.qext, c.qext, 5e-7)) << r.ToString();
    EXPECT_TRUE(RelNear(r.qsca, c.qsca, 5e-7)) << r.ToString();
  }
}

// ---------------------------------------------------------------------------------------------
// W. J. Wiscombe, "Mie scattering calculations: advances in technique and fast,
// vector-speed computer codes", NCAR Technical Note TN-140+STR (1979, revised 1996), MIEV0 test
// cases 5-19: Q_sca and g printed to 6 decimals (absolute tolerance 5e-7, the rounding bound),
// and S1 at 180 degrees to 6 significant digits (conjugated for our sign convention).
// Case 16 (x = 1e4, m = 1.5 - 1i) as printed differs from us by 7e-7 in Q_sca and 9.6e-7 in g;
// Du 2004 case j gives Q_sca = 1.236574 (ours 1.2365743), and a long-double BHMIE-style check
// gives g = 0.84630996 (ours 0.84630996): the listing's last digit is off, so that case gets 1.5e-6.
struct WiscombeCase {
  int id;
  double x;
  Complex m;
  double qsca, g;
  double tol = 5e-7;
};
const WiscombeCase kWiscombe[] = {
    {7, 10, {0.75, 0}, 2.232265, 0.896473},
    {8, 1000, {0.75, 0}, 1.997908, 0.844944},
    {9, 1, {1.33, 1e-5}, 0.093923, 0.184517},
    {10, 100, {1.33, 1e-5}, 2.096594, 0.868959},
    {11, 10000, {1.33, 1e-5}, 1.723857, 0.907840},
    {12, 0.055, {1.5, 1}, 0.000011, 0.000491},
    {13, 0.056, {1.5, 1}, 0.000012, 0.000509},
    {14, 1, {1.5, 1}, 0.663454, 0.192136},
    {15, 100, {1.5, 1}, 1.283697, 0.850252},
    {16, 10000, {1.5, 1}, 1.236575, 0.846309, 1.5e-6},
    {17, 1, {10, 10}, 2.049405, -0.110664},
    {18, 100, {10, 10}, 1.836785, 0.556215},
    {19, 10000, {10, 10}, 1.795393, 0.548194},
};

TEST(MieWiscombe1979, QscaAndG) {
  for (const WiscombeCase& c : kWiscombe) {
    SCOPED_TRACE("MIEV0 test case " + std::to_string(c.id));
    const MieResult r = Must(c.m, c.x);
    EXPECT_NEAR(r.qsca, c.qsca, c.tol) << r.ToString();
    EXPECT_NEAR(r.g, c.g, c.tol) << r.ToString();
  }
}

TEST(MieWiscombe1979, BackscatterAmplitude) {
  // MIEV0 test cases 5-8: m = 0.75, S1(180 deg) as printed by MIEV0 (n - ik convention).
  struct S {
    double x;
    Complex s1_miev0;
  } cases[] = {{0.099, {1.81756e-8, -1.64810e-4}},
               {0.101, {2.04875e-8, -1.74965e-4}},
               {10, {-1.07857, -3.60881e-2}},
               {1000, {1.70578e1, 4.84251e2}}};
  for (const S& c : cases) {
    SCOPED_TRACE("x = " + std::to_string(c.x));
    const MieCoefficients co = MustCoefficients({0.75, 0}, c.x);
    const Complex s1 = co.AmplitudesAt(-1.0).s1;
    const Complex expect = std::conj(c.s1_miev0);
    EXPECT_LE(std::abs(s1 - expect), 5e-6 * std::abs(expect)) << s1 << " vs " << expect;
    // Q_back = 4 |S1(pi)|^2 / x^2 (Bohren & Huffman 1983, eq. 4.82 and p. 122).
    EXPECT_TRUE(RelNear(co.result.qback, 4 * std::norm(s1) / (c.x * c.x), 1e-12));
  }
}

TEST(MieWiscombe1979, AngularCase14) {
  // MIEV0 test case 14 (m = 1.5 - 1i, x = 1), S1 and S2 at 0, 30, ..., 180 degrees to 6 decimals
  // (absolute tolerance 5e-7). Conjugated for our convention.
  const double s[7][4] = {{0.584080, 0.190515, 0.584080, 0.190515},
                          {0.565702, 0.187200, 0.500161, 0.145611},
                          {0.517525, 0.178443, 0.287964, 0.041054},
                          {0.456340, 0.167167, 0.0362285, -0.0618265},
                          {0.400212, 0.156643, -0.174875, -0.122959},
                          {0.362157, 0.149391, -0.305682, -0.143846},
                          {0.348844, 0.146829, -0.348844, -0.146829}};
  const MieCoefficients co = MustCoefficients({1.5, 1.0}, 1.0);
  for (int i = 0; i < 7; ++i) {
    const double mu = (i == 3) ? 0.0 : std::cos(kPi * i / 6);
    const Amplitudes a = co.AmplitudesAt(mu);
    EXPECT_NEAR(a.s1.real(), s[i][0], 5e-7) << "theta " << 30 * i;
    EXPECT_NEAR(a.s1.imag(), -s[i][1], 5e-7) << "theta " << 30 * i;
    EXPECT_NEAR(a.s2.real(), s[i][2], 5e-7) << "theta " << 30 * i;
    EXPECT_NEAR(a.s2.imag(), -s[i][3], 5e-7) << "theta " << 30 * i;
  }
}

// ---------------------------------------------------------------------------------------------
// C. F. Bohren & D. R. Huffman, "Absorption and Scattering of Light by Small Particles" (Wiley,
// 1983), Appendix A, BHMIE example output: m = 1.55, radius 0.525 um, lambda 0.6328 um in
// vacuum: Q_ext = Q_sca = 3.10543, Q_back = 2.92534, g = 0.63314 (5 decimals: tolerance 5e-6).
TEST(MieBohrenHuffman1983, AppendixExample) {
  const double x = kTwoPi * 0.525 / 0.6328;
  const MieResult r = Must({1.55, 0}, x);
  EXPECT_NEAR(r.qext, 3.10543, 5e-6);
  EXPECT_NEAR(r.qsca, 3.10543, 5e-6);
  EXPECT_NEAR(r.qback, 2.92534, 5e-6);
  EXPECT_NEAR(r.g, 0.63314, 5e-6);
  EXPECT_EQ(r.qabs, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Independent 50-digit values: tests/mie/reference/mie_mpmath.py (BH eq. 4.53 with mpmath's
// half-integer Bessel functions, no recurrences), output in tests/mie/reference/mie_mpmath.out,
// produced by `python3 tests/mie/reference/mie_mpmath.py` (mpmath 1.3.0). Tolerance: 1e-11
// relative (double rounding over up to ~50 terms), 1e-8 for |m - 1| = 1e-6, where the
// series' own conditioning is 1e-16 / |m - 1| (see docs/mie.md).
struct MpCase {
  const char* label;
  Complex m;
  double x;
  double qext, qsca, qabs, qback, g;
  double rel;
};
const MpCase kMp[] = {
    {"bh_1p55", {1.55, 0}, 5.2128196685671348, 3.1054255314658780957, 3.1054255314658780957, 0,
     2.925340649706013745, 0.63313675804089484409, 1e-11},
    {"bubble_0p64_x10", {0.64, 0}, 10, 1.7103857220546280966, 1.7103857220546280966, 0,
     0.11171759552444176237, 0.7610289465049437161, 1e-11},
    {"m0p5_x5", {0.5, 0}, 5, 2.0868986374115824917, 2.0868986374115824917, 0,
     0.079280493533499514016, 0.74196275452344565625, 1e-11},
    {"near1_x1", {1.000001, 0}, 1, 8.0899424560311993294e-13, 8.0899424560311993294e-13, 0,
     7.582851113640331327e-13, 0.16693251442457677393, 1e-8},
    {"near1_x100", {1.000001, 0}, 100, 1.9989381413045815857e-8, 1.9989381413045815857e-8, 0,
     2.4179229786845799242e-13, 0.99949310083146700656, 1e-8},
    {"metal_10p10i_x1", {10, 10}, 1, 2.5329930778963663752, 2.0494050069254810112,
     0.48358807097088536399, 3.3089965250755423353, -0.11066436104552768476, 1e-11},
    {"water_k1e-3_x50", {1.33, 1e-3}, 50, 1.9973756692152128467, 1.8291077093400208276,
     0.16826795987519201906, 0.3445896351391006893, 0.86500830739603972458, 1e-11},
    // x = 1000: Q_back is an alternating sum of ~1000 terms of size ~2n, about 1000 times its
    // value: 1e-10.
    {"tiny_k_x1000", {1.33, 1e-8}, 1000, 2.0165786280376231628, 2.0165444217758437926,
     0.000034206261779370227295, 0.67599848295223246838, 0.88309588576437363066, 1e-10},
    {"small_x1e-6", {1.5, 0.01}, 1e-6, 1.9930740665127259497e-8, 2.3077583311100607053e-25,
     1.9930740665127259266e-8, 3.4616374966634564218e-25, 1.9832975110900961168e-13, 1e-11},
    {"small_x1e-3", {1.5, 0}, 1e-3, 2.3068052378042251332e-13, 2.3068052378042251332e-13, 0,
     3.4602062227196134583e-13, 1.9833331756350949006e-7, 1e-11},
    {"absorbing_1p5_1i_x1", {1.5, 1}, 1, 2.3363209846726146589, 0.66345376151624625308,
     1.6728672231563684058, 0.57300255523892246565, 0.19213639589188631497, 1e-11},
};

TEST(MieMpmathReference, Efficiencies) {
  for (const MpCase& c : kMp) {
    SCOPED_TRACE(c.label);
    const MieResult r = Must(c.m, c.x);
    EXPECT_TRUE(RelNear(r.qext, c.qext, c.rel)) << r.ToString();
    EXPECT_TRUE(RelNear(r.qsca, c.qsca, c.rel)) << r.ToString();
    if (c.qabs == 0) {
      EXPECT_EQ(r.qabs, 0.0);
    } else {
      // Q_abs keeps its *relative* accuracy even when it is 1e-5 of Q_ext (tiny_k_x1000) or
      // when Q_sca is 1e-17 of it (small_x1e-6).
      EXPECT_TRUE(RelNear(r.qabs, c.qabs, c.rel)) << r.ToString();
    }
    EXPECT_TRUE(RelNear(r.qback, c.qback, c.rel)) << r.ToString();
    EXPECT_TRUE(RelNear(r.g, c.g, c.rel)) << r.ToString();
  }
}

TEST(MieMpmathReference, Amplitudes) {
  struct A {
    const char* label;
    Complex m;
    double x, theta_deg;
    Complex s1, s2;
    double rel;
  } cases[] = {
      {"bubble 0", {0.64, 0}, 10, 0, {42.7596430513657024, 17.5202558139217782}, {42.7596430513657024, 17.5202558139217782}, 1e-11},
      {"bubble 30", {0.64, 0}, 10, 30, {-12.9205742235672334, -3.92008928664659026}, {-13.0794947487745991, 1.36706744397024091}, 1e-11},
      {"bubble 90", {0.64, 0}, 10, 90, {-2.77485820206962789, 1.74117008886022225}, {-0.610865171637387723, 0.881061625733436985}, 1e-11},
      {"bubble 150", {0.64, 0}, 10, 150, {-1.06170722923973541, -1.30203525333101854}, {0.893142047192453095, 1.35734171154429108}, 1e-11},
      {"bubble 180", {0.64, 0}, 10, 180, {-1.35348949499466959, -0.980309173194925448}, {1.35348949499466959, 0.980309173194925448}, 1e-11},
      {"near1 0", {1.000001, 0}, 100, 0, {0.0000499734535326145396, -0.666667322809080417}, {0.0000499734535326145396, -0.666667322809080417}, 1e-8},
      {"near1 90", {1.000001, 0}, 100, 90, {1.39277798297736717e-8, -0.000099840543018043676}, {-9.59189285717721348e-11, 3.026182673764545e-11}, 1e-6},
      {"metal 0", {10, 10}, 1, 0, {0.633248269474091594, -0.417930508214202044}, {0.633248269474091594, -0.417930508214202044}, 1e-11},
      {"metal 90", {10, 10}, 1, 90, {0.523862844285174455, -0.667535240051367839}, {0.0788117189605836995, 0.343554374362492002}, 1e-11},
      {"metal 180", {10, 10}, 1, 180, {0.448546441363136913, -0.791236514077397444}, {-0.448546441363136913, 0.791236514077397444}, 1e-11},
      {"small 0", {1.5, 0.01}, 1e-6, 0, {4.98268516628181487e-21, -2.94136210394439293e-19}, {4.98268516628181487e-21, -2.94136210394439293e-19}, 1e-10},
      {"small 90", {1.5, 0.01}, 1e-6, 90, {4.98268516628037043e-21, -2.9413621039436985e-19}, {5.55560296561887954e-34, -1.38834814641020764e-32}, 1e-10},
  };
  for (const A& c : cases) {
    SCOPED_TRACE(c.label);
    const MieCoefficients co = MustCoefficients(c.m, c.x);
    const double mu = c.theta_deg == 90 ? 0.0 : std::cos(c.theta_deg * kPi / 180);
    const Amplitudes a = co.AmplitudesAt(mu);
    // Relative to the amplitude scale |S1| + |S2|: S2(90 deg) is itself a cancellation.
    const double scale = std::abs(c.s1) + std::abs(c.s2);
    EXPECT_LE(std::abs(a.s1 - c.s1), c.rel * scale) << a.s1 << " vs " << c.s1;
    EXPECT_LE(std::abs(a.s2 - c.s2), c.rel * scale) << a.s2 << " vs " << c.s2;
  }
}

// ---------------------------------------------------------------------------------------------
// Rayleigh limit (Bohren & Huffman 1983, eqs. 5.8 and 5.11): with K = (m^2 - 1)/(m^2 + 2),
// Q_sca = 8/3 x^4 |K|^2 and Q_abs = 4 x Im K, both with relative corrections O(x^2) (O(|m|^2 x^2)
// for large |m|); the phase function tends to 3 (1 + mu^2) / (16 pi) and g to 0.
TEST(MieRayleigh, SmallParticleLimit) {
  const Complex ms[] = {{1.5, 0}, {0.64, 0}, {1.33, 0.1}, {1.000001, 0}, {10, 10}, {0.5, 10}};
  for (Complex m : ms) {
    const double x = std::abs(m) > 3 ? 1e-5 : 1e-4;
    SCOPED_TRACE("m = " + std::to_string(m.real()) + "+" + std::to_string(m.imag()) + "i");
    const Complex K = (m * m - 1.0) / (m * m + 2.0);
    const double bound = 10 * std::norm(m) * x * x;  // the O(|m|^2 x^2) correction, generously
    const MieCoefficients co = MustCoefficients(m, x);
    EXPECT_TRUE(RelNear(co.result.qsca, 8.0 / 3.0 * std::pow(x, 4) * std::norm(K), bound));
    if (m.imag() > 0) {
      EXPECT_TRUE(RelNear(co.result.qabs, 4 * x * K.imag(), bound));
    }
    EXPECT_NEAR(co.result.g, 0.0, bound);
    for (double mu : {-1.0, -0.5, 0.0, 0.3, 1.0}) {
      EXPECT_TRUE(RelNear(co.Phase(mu), 3 * (1 + mu * mu) / (16 * kPi), bound)) << "mu " << mu;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Invariants over a sweep of the whole stated domain.
const Complex kSweepM[] = {{0.5, 0}, {0.64, 0}, {1.0 + 1e-6, 0}, {1.33, 1e-3}, {1.55, 0.01},
                           {1.5, 1}, {10, 0}, {10, 10}, {0.5, 10}, {1.0, 1e-6}};
const double kSweepX[] = {1e-6, 1e-3, 0.1, 1, 5.2128, 10, 100, 1000, 2e4};

TEST(MieInvariants, OpticalTheorem) {
  // Q_ext = 4/x^2 Re S(0) (Bohren & Huffman 1983, eq. 4.76); our Q_ext is Q_sca + Q_abs from
  // separate sums, S(0) is the amplitude series: this checks the Wronskian form of Q_abs.
  for (Complex m : kSweepM) {
    for (double x : kSweepX) {
      SCOPED_TRACE("m=" + std::to_string(m.real()) + "+" + std::to_string(m.imag()) + "i x=" + std::to_string(x));
      const MieCoefficients co = MustCoefficients(m, x);
      const Amplitudes f = co.AmplitudesAt(1.0);
      EXPECT_LE(std::abs(f.s1 - f.s2), 1e-12 * std::abs(f.s1));
      EXPECT_TRUE(RelNear(4 / (x * x) * f.s1.real(), co.result.qext, 1e-9)) << co.result.ToString();
      const Amplitudes b = co.AmplitudesAt(-1.0);
      EXPECT_LE(std::abs(b.s1 + b.s2), 1e-12 * std::abs(b.s1) + 1e-300);
    }
  }
}

TEST(MieInvariants, FiniteAndInRange) {
  for (Complex m : kSweepM) {
    for (double x : kSweepX) {
      SCOPED_TRACE("m=" + std::to_string(m.real()) + "+" + std::to_string(m.imag()) + "i x=" + std::to_string(x));
      const MieCoefficients co = MustCoefficients(m, x);
      const MieResult& r = co.result;
      for (double v : {r.qext, r.qsca, r.qabs, r.qback, r.g}) ASSERT_TRUE(std::isfinite(v)) << r.ToString();
      EXPECT_GT(r.qsca, 0);
      EXPECT_GE(r.qabs, 0);
      if (m.imag() > 0) {
        EXPECT_GT(r.qabs, 0);
      }
      EXPECT_EQ(r.qext, r.qsca + r.qabs);
      EXPECT_GE(r.qback, 0);
      EXPECT_LE(std::fabs(r.g), 1.0);
      // |a_n|, |b_n| <= 1 bounds every efficiency by the number of terms; for x >= 100 the
      // extinction paradox keeps Q_ext near 2.
      EXPECT_LE(r.qext, 4.0 * (r.terms + 1.0) * (r.terms + 1.0) / (x * x));
      if (x >= 100 && std::abs(m - 1.0) > 0.1) {
        EXPECT_GT(r.qext, 1.9);
        EXPECT_LT(r.qext, 2.2);
      }
      EXPECT_GE(r.terms, WiscombeTerms(x));
      for (double mu : {-1.0, -0.3, 0.0, 0.7, 1.0}) {
        const double p = co.Phase(mu);
        EXPECT_TRUE(std::isfinite(p) && p >= 0) << "mu " << mu << " p " << p;
      }
    }
  }
}

TEST(MieInvariants, AbsorptionIsExactlyZeroWithoutK) {
  for (double n : {0.5, 0.64, 1.0 + 1e-6, 1.33, 1.55, 3.0, 10.0}) {
    for (double x : kSweepX) {
      EXPECT_EQ(Must({n, 0}, x).qabs, 0.0) << "n " << n << " x " << x;
    }
  }
}

TEST(MieInvariants, AbsorptionIsLinearInSmallK) {
  // dQ_abs/dk is finite at k = 0, so Q_abs(k) / k converges as k -> 0; a Q_ext - Q_sca
  // subtraction would lose all digits at k = 1e-12. The relative O(k) change bounds the tolerance.
  for (double x : {0.01, 1.0, 30.0, 1000.0}) {
    const double q1 = Must({1.33, 1e-9}, x).qabs;
    const double q2 = Must({1.33, 1e-12}, x).qabs;
    EXPECT_TRUE(RelNear(q2 * 1e3, q1, 1e-5)) << "x " << x;
  }
}

TEST(MieInvariants, PhaseIntegratesToOneWithMeanCosineG) {
  for (Complex m : {Complex(1.55, 0), Complex(0.64, 0), Complex(1.33, 1e-3), Complex(10, 10), Complex(1.0 + 1e-6, 0)}) {
    for (double x : {0.01, 0.5, 3.0, 20.0, 150.0}) {
      SCOPED_TRACE("m=" + std::to_string(m.real()) + "+" + std::to_string(m.imag()) + "i x=" + std::to_string(x));
      const MieCoefficients co = MustCoefficients(m, x);
      const int panels = std::max(8, static_cast<int>(4 * x));
      const double norm = SphereIntegral([&](double mu) { return co.Phase(mu); }, panels);
      const double mean = SphereIntegral([&](double mu) { return mu * co.Phase(mu); }, panels);
      EXPECT_NEAR(norm, 1.0, 1e-10);
      EXPECT_NEAR(mean, co.result.g, 1e-10);
    }
  }
}

TEST(MieInvariants, ComputeAngularMatchesCoefficients) {
  const std::vector<double> mus = {-1, -0.5, 0, 0.5, 1};
  auto ang = ComputeAngular({1.55, 0.01}, 5.2128, mus);
  ASSERT_TRUE(ang.ok()) << ang.status().ToString();
  const MieCoefficients co = MustCoefficients({1.55, 0.01}, 5.2128);
  ASSERT_EQ(ang->phase.size(), mus.size());
  for (size_t i = 0; i < mus.size(); ++i) {
    EXPECT_EQ(ang->amplitudes[i].s1, co.AmplitudesAt(mus[i]).s1);
    EXPECT_EQ(ang->amplitudes[i].s2, co.AmplitudesAt(mus[i]).s2);
    EXPECT_TRUE(RelNear(ang->phase[i], co.Phase(mus[i]), 1e-13));
    const double s = std::norm(ang->amplitudes[i].s1) + std::norm(ang->amplitudes[i].s2);
    EXPECT_TRUE(RelNear(ang->phase[i], s / (kTwoPi * 5.2128 * 5.2128 * ang->result.qsca), 1e-12));
  }
  EXPECT_EQ(ang->result.qext, co.result.qext);
}

// AddPhase (the batched S+ / S- evaluation the media use) is the same function as Phase.
// Tolerance: both sum the same ~N terms of size up to |S(0)|, so they may differ by ~N eps |S(0)|
// in an amplitude, i.e. by 1e-15 N p(0) (with margin) in p where p itself is small; else 1e-13
// relative. The count (77) is not a multiple of the block of angles, and the values are added to.
TEST(MieInvariants, AddPhaseMatchesPhase) {
  std::vector<double> mus = {-1, 1};
  for (int i = 1; i < 76; ++i) mus.push_back(std::cos(kPi * i / 76.0));
  for (Complex m : {Complex(1.55, 0), Complex(0.64, 0), Complex(1.33, 1e-3), Complex(10, 10), Complex(1.0, 0)}) {
    for (double x : {1e-6, 0.5, 3.0, 20.0, 150.0, 2000.0}) {
      SCOPED_TRACE("m=" + std::to_string(m.real()) + "+" + std::to_string(m.imag()) + "i x=" + std::to_string(x));
      const MieCoefficients co = MustCoefficients(m, x);
      std::vector<double> values(mus.size(), 1.0);
      co.AddPhase(mus.data(), mus.size(), 2.5, values.data());
      const double p0 = co.Phase(1.0);
      for (size_t i = 0; i < mus.size(); ++i) {
        const double p = co.Phase(mus[i]);
        EXPECT_NEAR((values[i] - 1.0) / 2.5, p, 1e-13 * p + 1e-15 * co.result.terms * p0 + 1e-15) << "mu " << mus[i];
      }
    }
  }
}

// A mixture of spheres of different sizes (different term counts share the angular functions)
// is the weighted sum of their phase functions; same tolerance as above.
TEST(MieInvariants, AddPhaseMixtureIsTheWeightedSum) {
  std::vector<double> mus = {-1, 1};
  for (int i = 1; i < 40; ++i) mus.push_back(std::cos(kPi * i / 40.0));
  std::vector<MieCoefficients> spheres;
  for (double x : {0.3, 7.0, 60.0}) spheres.push_back(MustCoefficients({1.33, 1e-3}, x));
  spheres.push_back(MustCoefficients({1.0, 0.0}, 5.0));  // the m -> 1 limit shape
  const std::vector<const MieCoefficients*> parts = {&spheres[0], &spheres[1], &spheres[2], &spheres[3]};
  const std::vector<double> weights = {0.5, 0.25, 0.2, 0.05};
  std::vector<double> values(mus.size(), 0.0);
  AddPhaseMixture(parts, weights, mus.data(), mus.size(), values.data());
  for (size_t i = 0; i < mus.size(); ++i) {
    double want = 0, bound = 1e-15;
    for (size_t k = 0; k < parts.size(); ++k) {
      const double p = parts[k]->Phase(mus[i]);
      want += weights[k] * p;
      bound += weights[k] * (1e-13 * p + 1e-15 * parts[k]->result.terms * parts[k]->Phase(1.0));
    }
    EXPECT_NEAR(values[i], want, bound) << "mu " << mus[i];
  }
}

// ---------------------------------------------------------------------------------------------
// m -> 1: no particle at all gives exact zeros; the shape is continuous in m.
TEST(MieNearOne, ExactlyOneIsNoScatterer) {
  for (double x : {1e-6, 1.0, 10.0, 2e4}) {
    SCOPED_TRACE("x = " + std::to_string(x));
    const MieCoefficients co = MustCoefficients({1.0, 0.0}, x);
    EXPECT_EQ(co.result.qext, 0.0);
    EXPECT_EQ(co.result.qsca, 0.0);
    EXPECT_EQ(co.result.qabs, 0.0);
    EXPECT_EQ(co.result.qback, 0.0);
    EXPECT_EQ(co.AmplitudesAt(1.0).s1, Complex(0, 0));
    EXPECT_TRUE(std::isfinite(co.Phase(1.0)) && std::isfinite(co.Phase(-1.0)));
    if (x > 100) continue;  // the quadrature below would need ~4x panels of 16 nodes
    EXPECT_NEAR(SphereIntegral([&](double mu) { return co.Phase(mu); }, std::max(8, static_cast<int>(4 * x))),
                1.0, 1e-10);
    const MieCoefficients near = MustCoefficients({1.0 + 1e-6, 0.0}, x);
    // The shape depends on m - 1 at first order through the phase shift 2 x (m - 1): the
    // change between offsets 1e-8 and 1e-6, relative to the forward peak, is bounded by a few
    // times 2 x 1e-6 (near the zeros of the Rayleigh-Gans form factor a relative bound would not be).
    const double tol = 1e-6 + 10 * x * 1e-6;
    EXPECT_NEAR(co.result.g, near.result.g, tol);
    for (double mu : {-1.0, 0.0, 0.5, 1.0}) {
      EXPECT_NEAR(co.Phase(mu), near.Phase(mu), tol * near.Phase(1.0)) << "mu " << mu;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Input validation: errors name the argument.
TEST(MieValidation, BadInputNamesTheField) {
  const double nan = std::nan("");
  struct Bad {
    Complex m;
    double x;
    const char* field;
  } bad[] = {{{1.5, 0}, 0.0, "x:"},       {{1.5, 0}, -1.0, "x:"},   {{1.5, 0}, nan, "x:"},
             {{1.5, 0}, INFINITY, "x:"}, {{1.5, 0}, 2.1e4, "x:"},  {{1.5, -0.1}, 1.0, "m:"},
             {{0.0, 0.1}, 1.0, "m:"},    {{nan, 0}, 1.0, "m:"},    {{1.5, nan}, 1.0, "m:"},
             {{2000, 0}, 2e4, "m:"},      {{1.5, 0}, 1e-9, "x:"},   {{1e-4, 0}, 1.0, "m:"}};
  for (const Bad& b : bad) {
    auto r = Compute(b.m, b.x);
    ASSERT_FALSE(r.ok()) << b.m << " " << b.x;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind(b.field, 0), 0u) << r.status().message();
  }
  auto a = ComputeAngular({1.5, 0}, 1.0, {0.0, 1.5});
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().message().rfind("mus[1]:", 0), 0u) << a.status().message();
}

TEST(MieParse, ComplexIndex) {
  struct Good {
    const char* text;
    Complex m;
  } good[] = {{"1.55+0.01i", {1.55, 0.01}}, {"1.55-0i", {1.55, 0}}, {"1.33", {1.33, 0}},
              {"1.5+1e-3i", {1.5, 1e-3}},   {"1.5E+0+2.5e-1i", {1.5, 0.25}}, {"10+10j", {10, 10}},
              {"1.5-0.1i", {1.5, -0.1}},    {"1.5+i", {1.5, 1}}};
  for (const Good& g : good) {
    auto r = ParseComplexIndex(g.text);
    ASSERT_TRUE(r.ok()) << g.text << ": " << r.status().ToString();
    EXPECT_EQ(*r, g.m) << g.text;
  }
  for (const char* text : {"", "abc", "1.5+", "1.5+0.1", "1.5+xi", "nan", "1.5+nani", "+0.1i",
                           "0.1i", "1.5 +0.1i", "1.5+0.1ii", "inf", "1e999"}) {
    auto r = ParseComplexIndex(text);
    EXPECT_FALSE(r.ok()) << "'" << text << "' parsed as " << (r.ok() ? *r : Complex());
    if (!r.ok()) {
      EXPECT_EQ(r.status().message().rfind("m:", 0), 0u) << r.status().message();
    }
  }
}

}  // namespace
}  // namespace weft::mie
