// Mie series for a homogeneous sphere. Notation follows Bohren & Huffman (1983), ch. 4:
//   psi_n(x) = x j_n(x), eta_n(x) = x y_n(x), xi_n = psi_n + i eta_n = x h_n^(1)(x),
//   D_n(z) = psi_n'(z) / psi_n(z),
//   a_n = [(D_n(mx)/m + n/x) psi_n - psi_{n-1}] / [(D_n(mx)/m + n/x) xi_n - xi_{n-1}],
//   b_n = [(m D_n(mx) + n/x) psi_n - psi_{n-1}] / [(m D_n(mx) + n/x) xi_n - xi_{n-1}]
// (BH eq. 4.88). Why each numerical choice is made is in docs/mie.md.
#include "core/mie/mie.h"

#include <algorithm>
#include <cerrno>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/base/math.h"

namespace weft::mie {
namespace {

using Complex = std::complex<double>;

constexpr double kMaxX = 2e4;
// Below these the series is still finite in tests down to x = 1e-10 and |m| = 1e-6; the limits
// keep a margin. (The domain is 1e-6 <= x, 0.5 <= Re m.)
constexpr double kMinX = 1e-8;
constexpr double kMinAbsM = 1e-3;
constexpr double kMaxMx = 2e7;
// Terms beyond Wiscombe's count that may be added while they still matter: 4 + 2 x^(1/3)
// (at x = 2e4 the rule below needs about 16 more; capping there changes results by < 4e-11).
constexpr int kExtraTerms = 4;
// Stop (at n >= Wiscombe's count) once a term's share of the first-order sum
// sum (2n+1)(|a_n| + |b_n|) (the scale of S(0) and Q_ext; L1 norms of the complex values)
// falls below this: the truncation error is then below double rounding.
constexpr double kTermTolerance = 1e-16;
// Below this Q_sca the phase function is taken from the m -> 1 limit shape.
constexpr double kTinyQsca = 1e-280;
constexpr double kShapeOffset = 1e-8;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// D_n(z) from Lentz's (1976) continued fraction for the Bessel ratio
//   J_{nu-1}(z) / J_nu(z) = b_0 - 1/(b_1 - 1/(b_2 - ...)),  b_j = 2 (nu + j) / z,  nu = n + 1/2,
// (from J_{nu-1} + J_{nu+1} = (2 nu / z) J_nu), evaluated with the modified Lentz algorithm
// (Thompson & Barnett 1986), and D_n(z) = J_{n-1/2}(z)/J_{n+1/2}(z) - n/z. The fraction converges
// for every z (J is the minimal solution, Pincherle's theorem); it needs about |z| - n terms when
// n < |z|, so the cost is bounded by O(|m| x), without the O(|m| x) memory a downward recurrence
// from n ~ |m| x would need.
template <typename T>
T LogDerivativeCF(int n, T z) {
  const T inv_z = T(1.0) / z;
  const double nu = n + 0.5;
  const double tiny = 1e-300;
  T f = (2.0 * nu) * inv_z;
  if (f == T(0.0)) f = T(tiny);
  T c = f;
  T d = T(0.0);
  const double max_iter = 10.0 * std::abs(z) + 10000.0;
  for (int j = 1; j < max_iter; ++j) {
    const T b = (2.0 * (nu + j)) * inv_z;
    d = b - d;
    if (d == T(0.0)) d = T(tiny);
    d = T(1.0) / d;
    c = b - T(1.0) / c;
    if (c == T(0.0)) c = T(tiny);
    const T delta = c * d;
    f *= delta;
    if (std::norm(delta - T(1.0)) < 16 * DBL_EPSILON * DBL_EPSILON) break;
  }
  return f - static_cast<double>(n) * inv_z;
}

// 1/w with one real division (|w| stays far inside [1e-150, 1e150] wherever this is used).
inline double Reciprocal(double w) { return 1.0 / w; }
inline Complex Reciprocal(Complex w) { return std::conj(w) * (1.0 / std::norm(w)); }

// R_n(z) = D_n(z) - (n+1)/z, the part of the log-derivative that remains after its leading
// small-z term, by the downward recurrence R_{n-1} = -z / (2n + 1 + z R_n) (BH eq. 4.89,
// D_{n-1} = n/z - 1/(D_n + n/z), rewritten; stable downwards for all z). Keeping R instead of D
// lets the numerators of a_n, b_n cancel their O(1/x) terms analytically when x is small.
//
// The start value R_N (N = hi + 2):
//  - if rho = |z| / 2N < 0.35: the same recurrence run down from R = 0 at N + depth. That is the
//    continued fraction R_N = -z/(2N+3 - z^2/(2N+5 - ...)) evaluated backwards; each level
//    damps the neglected tail by at most rho^2, so depth = ln(1e-17) / (2 ln rho) (<= 19) levels
//    leave it below 1e-17. Cheaper than Lentz when the orders are well above |z|.
//  - otherwise Lentz's continued fraction for D_N minus (N+1)/z (|z| >~ N: no cancellation).
template <typename T>
T RemainderStart(T z, int start) {
  const double rho = std::sqrt(std::norm(z)) / (2.0 * start);
  if (rho < 0.35) {
    const int depth = rho > 0 ? static_cast<int>(std::ceil(std::log(1e-17) / (2 * std::log(rho)))) : 1;
    T r = T(0.0);
    for (int n = start + depth; n > start; --n) r = -z * Reciprocal(static_cast<double>(2 * n + 1) + z * r);
    return r;
  }
  return LogDerivativeCF(start, z) - static_cast<double>(start + 1) / z;
}

// Both remainders, R_n(mx) for n = 0..hi and R_n(x) for n = lo_x..hi (lo_x > hi: none), in one
// loop: the two downward recurrences are independent chains of divisions, and interleaving them
// lets the second run in the latency of the first.
void RemainderPair(Complex z, double x, int lo_x, int hi, std::vector<Complex>* rm, std::vector<double>* rx) {
  rm->assign(hi + 1, Complex(0.0));
  rx->assign(hi + 1, 0.0);
  const int start = hi + 2;
  const bool real = lo_x <= hi;
  Complex r = RemainderStart(z, start);
  double q = real ? RemainderStart(x, start) : 0.0;
  for (int n = start; n > 0; --n) {
    Complex den = static_cast<double>(2 * n + 1) + z * r;
    if (den == Complex(0.0)) den = Complex(1e-300);  // an exact pole: keep the recurrence finite
    r = -z * Reciprocal(den);
    if (real && n > lo_x) {
      double dq = static_cast<double>(2 * n + 1) + x * q;
      if (dq == 0.0) dq = 1e-300;
      q = -x / dq;
    }
    if (n - 1 <= hi) {
      (*rm)[n - 1] = r;
      if (real && n > lo_x) (*rx)[n - 1] = q;
    }
  }
}

// Wiscombe's term count, given c = cbrt(x).
int WiscombeTermsFromCbrt(double x, double c) {
  // Wiscombe (1980), Appl. Opt. 19, 1505, eq. (R.1) of the NCAR note: N = x + c x^(1/3) + d.
  double n;
  if (x <= 8) {
    n = x + 4.0 * c + 1.0;
  } else if (x < 4200) {
    n = x + 4.05 * c + 2.0;
  } else {
    n = x + 4.0 * c + 2.0;
  }
  return std::max(1, static_cast<int>(std::ceil(n)));
}

// Running sums of the series, fed the terms of order n = 1, 2, ... in turn.
struct SeriesSums {
  double sca = 0, abs = 0, l1 = 0, g = 0;
  Complex back = 0;
  Complex a_prev = 0, b_prev = 0;
  double sign = -1;      // (-1)^n
  double inv_next = 1;  // 1/n for the next order

  // Adds a_n, b_n; `ab` = (Re a_n - |a_n|^2) + (Re b_n - |b_n|^2), the absorption term.
  // Returns true when the series may stop after this term (n >= Wiscombe's count and the term's
  // share of sum (2n+1)(|a_n| + |b_n|) below kTermTolerance).
  [[gnu::always_inline]] bool Add(int n, Complex an, Complex bn, double ab, int n_w) {
    const double w = 2.0 * n + 1.0;
    sca += w * (std::norm(an) + std::norm(bn));
    abs += w * ab;
    // Asymmetry sum (BH eq. 4.83), with the cross term of orders n-1 and n added at order n:
    // (n-1)(n+1)/n = n - 1/n and (2n+1)/(n(n+1)) = 1/n + 1/(n+1), one division per order.
    const double inv_n = inv_next;  // 1/n, from the previous order
    inv_next = 1.0 / (n + 1.0);
    if (n > 1) {
      g += (n - inv_n) * (a_prev.real() * an.real() + a_prev.imag() * an.imag() + b_prev.real() * bn.real() +
                          b_prev.imag() * bn.imag());
    }
    g += (inv_n + inv_next) * (an.real() * bn.real() + an.imag() * bn.imag());
    back += (sign * w) * (an - bn);
    sign = -sign;
    a_prev = an;
    b_prev = bn;
    const double t = w * (std::fabs(an.real()) + std::fabs(an.imag()) + std::fabs(bn.real()) + std::fabs(bn.imag()));
    l1 += t;
    return n >= n_w && t <= kTermTolerance * l1;
  }

  MieResult Finish(double x, int terms) const {
    const double inv_x2 = 1.0 / (x * x);
    MieResult r;
    r.terms = terms;
    r.qsca = 2.0 * inv_x2 * sca;
    r.qabs = 2.0 * inv_x2 * abs + 0.0;  // + 0.0 turns -0 into +0
    if (r.qabs < 0) r.qabs = 0;          // round-off only: each term is >= 0 for k >= 0
    r.qext = r.qsca + r.qabs;
    r.qback = std::norm(back) * inv_x2;
    r.g = r.qsca > 0 ? 4.0 * inv_x2 * g / r.qsca : 0.0;
    return r;
  }
};

// a_n = P_a / (P_a + i Q_a) and b_n likewise, with P = u psi_n - psi_{n-1} (passed in, possibly
// in its rearranged form) and Q = u eta_n - eta_{n-1}; adds them to `sums` (and to `out` if not
// null). Returns true when the series may stop. Forced inline: it is the body of both loops.
[[gnu::always_inline]] inline bool AddTerm(int n, Complex ua, Complex ub, Complex pa, Complex pb, double eta,
                                           double eta_prev, int n_w, SeriesSums* sums, MieCoefficients* out) {
  const Complex qa = ua * eta - eta_prev, qb = ub * eta - eta_prev;
  const Complex den_a(pa.real() - qa.imag(), pa.imag() + qa.real());
  const Complex den_b(pb.real() - qb.imag(), pb.imag() + qb.real());
  // 1/|den|^2 serves both a_n = P conj(den) / |den|^2 and the absorption term. |den| grows
  // like eta_n n/x at small x; the loop ends long before |den|^2 could overflow, but if it
  // ever did, fall back to the scaled complex division (and a zero absorption term).
  const double na = std::norm(den_a), nb = std::norm(den_b);
  Complex an, bn;
  double ab;
  if (na < 1e150 && nb < 1e150) [[likely]] {
    // One division for both: 1/na = nb / (na nb).
    const double inv = 1.0 / (na * nb);
    const double ia = nb * inv, ib = na * inv;
    an = pa * std::conj(den_a) * ia;
    bn = pb * std::conj(den_b) * ib;
    // Re a_n - |a_n|^2 = Im(P conj Q) / |P + iQ|^2 with den = P + iQ, and the Wronskian
    // psi_{n-1} eta_n - psi_n eta_{n-1} = -1 turns Im(P conj Q) into -Im(ua): exact 0 for k = 0.
    ab = -ua.imag() * ia - ub.imag() * ib;
  } else {
    const bool finite = na < 1e300 && nb < 1e300;
    const double ia = finite ? 1.0 / na : 0.0, ib = finite ? 1.0 / nb : 0.0;
    an = finite ? pa * std::conj(den_a) * ia : pa / den_a;
    bn = finite ? pb * std::conj(den_b) * ib : pb / den_b;
    ab = -ua.imag() * ia - ub.imag() * ib;
  }
  if (out != nullptr) {
    out->a.push_back(an);
    out->b.push_back(bn);
  }
  return sums->Add(n, an, bn, ab, n_w);
}

// cot z for Im z >= 0: (sin a cos a - i sinh b cosh b) / (sin^2 a + sinh^2 b), z = a + i b, which
// has no cancellation; for b > 20 it is -i to within e^{-2b} < 5e-18.
Complex Cot(Complex z) {
  const double a = z.real(), b = z.imag();
  if (b > 20) return Complex(0.0, -1.0);
  double s, c;
  ::sincos(a, &s, &c);
  // sinh b and cosh b from one expm1 (no cancellation for small b): e = e^b - 1.
  const double e = std::expm1(b);
  const double sh = 0.5 * e * (e + 2.0) / (e + 1.0), ch = sh + 1.0 / (e + 1.0);
  const double inv = 1.0 / (s * s + sh * sh);
  return Complex(s * c * inv, -sh * ch * inv);
}

// Wiscombe's (1979, NCAR TN-140, rev. 1996, BIGA; 1980, Appl. Opt. 19, 1505, eqs. 6-8)
// criterion for the upward recurrence of D_n(mx) when amplitudes are wanted,
// Im(m) x < 3.9 - 10.8 Re(m) + 13.78 Re(m)^2 for 1 <= Re(m) <= 10, Im(m) <= 10, tightened here for
// double precision, plus the conditions of the textbook numerators (docs/mie.md, "Recurrence for
// D_n"): x >= kUpwardMinX (no small-x cancellation) and |m - 1| >= kUpwardMinDeltaM.
constexpr double kUpwardMinX = 1.0;
constexpr double kUpwardMinDeltaM = 0.1;
constexpr double kUpwardWiscombeFraction = 0.4;
bool UseUpward(Complex m, double x) {
  const double n = m.real(), k = m.imag();
  if (!(n >= 1.0 && n <= 10.0 && k <= 10.0)) return false;
  if (x < kUpwardMinX || std::norm(m - 1.0) < kUpwardMinDeltaM * kUpwardMinDeltaM) return false;
  return k * x < kUpwardWiscombeFraction * (3.9 + n * (-10.8 + 13.78 * n));
}

// The series with every recurrence upward, in one pass (Wiscombe's regime, see UseUpward):
// D_n(mx) = 1 / (n/(mx) - D_{n-1}(mx)) - n/(mx) from D_0 = cot(mx) (BH eq. 4.89 read upwards),
// psi_n and eta_n upward, and the textbook numerators.
MieResult UpwardSeries(Complex m, double x, int n_w, int n_max, MieCoefficients* out) {
  const double inv_x = 1.0 / x;
  const Complex z = m * x;
  const Complex inv_z = Reciprocal(z);
  const Complex inv_m = Reciprocal(m);
  Complex d = Cot(z);  // D_0(mx)
  const double sx = std::sin(x), cx = std::cos(x);
  double psi_prev = sx, psi = sx * inv_x - cx;      // psi_0, psi_1
  double eta_prev = -cx, eta = -cx * inv_x - sx;    // eta_0, eta_1
  SeriesSums sums;
  int terms = n_max;
  for (int n = 1; n <= n_max; ++n) {
    const Complex nz = static_cast<double>(n) * inv_z;
    Complex t = nz - d;
    if (t == Complex(0.0)) t = Complex(1e-300);  // an exact pole: keep the recurrence finite
    d = Reciprocal(t) - nz;                        // D_n(mx)
    const double n_over_x = n * inv_x;
    const Complex ua = d * inv_m + n_over_x;
    const Complex ub = d * m + n_over_x;
    const Complex pa = ua * psi - psi_prev, pb = ub * psi - psi_prev;
    if (AddTerm(n, ua, ub, pa, pb, eta, eta_prev, n_w, &sums, out)) {
      terms = n;
      break;
    }
    const double f = (2.0 * n + 1.0) * inv_x;
    const double psi_next = f * psi - psi_prev, eta_next = f * eta - eta_prev;
    psi_prev = psi;
    eta_prev = eta;
    psi = psi_next;
    eta = eta_next;
  }
  return sums.Finish(x, terms);
}

// The series with D_n(mx) downward (every m and x), see RemainderPair and docs/mie.md.
MieResult DownwardSeries(Complex m, double x, int n_w, int n_max, MieCoefficients* out) {
  // R_n(mx) and R_n(x), n = 0..n_max (R_n(x) only where n > x).
  const Complex z = m * x;
  // Scratch reused between calls on the same thread (no allocation per evaluation).
  thread_local std::vector<Complex> rm;
  thread_local std::vector<double> rx;

  // Orders n >= n_ratio (n > x) take psi_n from the ratio form and the rearranged numerators.
  const int n_ratio = static_cast<int>(std::floor(x)) + 1;
  RemainderPair(z, x, n_ratio, n_max, &rm, &rx);
  // 1 - m^2, formed as (1 - m)(1 + m) so that it keeps its digits when m is near 1.
  const Complex one_minus_m2 = (1.0 - m) * (1.0 + m);

  const Complex inv_m = 1.0 / m;
  const double sx = std::sin(x), cx = std::cos(x);
  double psi_prev = sx;    // psi_0
  double eta_prev = -cx;   // eta_0
  double psi = 0, eta = -cx / x - sx;  // eta_1; psi_1 below
  if (1 < n_ratio) {
    psi = sx / x - cx;
  } else {
    psi = psi_prev / (rx[1] + 3.0 / x);
  }

  int terms = n_max;
  const Complex inv_z = 1.0 / z;
  const double inv_x = 1.0 / x;
  SeriesSums sums;
  for (int n = 1; n <= n_max; ++n) {
    if (n > 1) {
      // Advance psi, eta from order n-1 to n.
      const double f = (2.0 * n - 1.0) * inv_x;
      const double eta_next = f * eta - eta_prev;
      // psi_{n-1} = psi_n (D_n(x) + n/x) = psi_n (R_n(x) + (2n+1)/x): no cancellation for n > x.
      const double psi_next = (n < n_ratio) ? f * psi - psi_prev : psi / (rx[n] + (2.0 * n + 1.0) * inv_x);
      psi_prev = psi;
      eta_prev = eta;
      psi = psi_next;
      eta = eta_next;
    }
    const double n_over_x = n * inv_x;
    const Complex dmn = rm[n] + static_cast<double>(n + 1) * inv_z;  // D_n(mx)
    const Complex ua = dmn * inv_m + n_over_x;
    const Complex ub = dmn * m + n_over_x;
    // Numerators P = u psi_n - psi_{n-1}. Where n > x, psi_{n-1} = psi_n (D_n(x) + n/x) turns
    // them into psi_n (D_n(mx)/m - D_n(x)) and psi_n (m D_n(mx) - D_n(x)), whose leading
    // (n+1)/x terms cancel exactly in terms of R (small-x forms without cancellation):
    //   D_n(mx)/m - D_n(x) = (n+1)(1 - m^2)/(m^2 x) + R_n(mx)/m - R_n(x),
    //   m D_n(mx) - D_n(x) = m R_n(mx) - R_n(x).
    Complex pa, pb;
    if (n < n_ratio) {
      pa = ua * psi - psi_prev;
      pb = ub * psi - psi_prev;
    } else {
      pa = psi * ((n + 1.0) * one_minus_m2 * inv_m * inv_m / x + rm[n] * inv_m - rx[n]);
      pb = psi * (m * rm[n] - rx[n]);
    }
    if (AddTerm(n, ua, ub, pa, pb, eta, eta_prev, n_w, &sums, out)) {
      terms = n;
      break;
    }
  }
  return sums.Finish(x, terms);
}

// The series for a given m (m != 1): the efficiencies, and the coefficients if `out` is not null.
MieResult Series(Complex m, double x, MieCoefficients* out) {
  const double cbrt_x = std::cbrt(x);
  const int n_w = WiscombeTermsFromCbrt(x, cbrt_x);
  const int n_max = n_w + kExtraTerms + 2 * static_cast<int>(std::ceil(cbrt_x));
  if (out != nullptr) {
    out->x = x;
    out->a.clear();
    out->b.clear();
    out->a.reserve(n_max);
    out->b.reserve(n_max);
  }
  const MieResult r =
      UseUpward(m, x) ? UpwardSeries(m, x, n_w, n_max, out) : DownwardSeries(m, x, n_w, n_max, out);
  if (out != nullptr) out->result = r;
  return r;
}

MieCoefficients Series(Complex m, double x) {
  MieCoefficients out;
  Series(m, x, &out);
  return out;
}

Status CheckFinite(const MieResult& r) {
  for (double v : {r.qext, r.qsca, r.qabs, r.qback, r.g}) {
    if (!std::isfinite(v)) return Internal("mie: non-finite result " + r.ToString());
  }
  return Status::Ok();
}
}  // namespace

std::string MieResult::ToString() const {
  return "MieResult{qext=" + Num(qext) + ", qsca=" + Num(qsca) + ", qabs=" + Num(qabs) +
         ", qback=" + Num(qback) + ", g=" + Num(g) + ", terms=" + std::to_string(terms) + "}";
}

int WiscombeTerms(double x) { return WiscombeTermsFromCbrt(x, std::cbrt(x)); }

Status ValidateMieInput(std::complex<double> m, double x) {
  if (!std::isfinite(x)) return InvalidArgument("x", "must be finite, got " + Num(x));
  if (!(x > 0)) return InvalidArgument("x", "must be > 0, got " + Num(x));
  if (x < kMinX) return InvalidArgument("x", "must be >= 1e-8 (use the Rayleigh limit below), got " + Num(x));
  if (x > kMaxX) return InvalidArgument("x", "must be <= 2e4, got " + Num(x));
  if (!std::isfinite(m.real()) || !std::isfinite(m.imag())) {
    return InvalidArgument("m", "must be finite, got " + Num(m.real()) + "+" + Num(m.imag()) + "i");
  }
  if (!(m.real() > 0)) return InvalidArgument("m", "real part n must be > 0, got " + Num(m.real()));
  if (m.imag() < 0) {
    return InvalidArgument("m", "imaginary part k must be >= 0 (k > 0 absorbs), got " + Num(m.imag()));
  }
  const double abs_m = std::abs(m);
  if (abs_m < kMinAbsM) return InvalidArgument("m", "|m| must be >= 1e-3, got " + Num(abs_m));
  if (abs_m * x > kMaxMx) {
    return InvalidArgument("m", "|m| x must be <= 2e7, got " + Num(abs_m * x));
  }
  return Status::Ok();
}

StatusOr<MieCoefficients> ComputeCoefficients(std::complex<double> m, double x) {
  WEFT_RETURN_IF_ERROR(ValidateMieInput(m, x));
  if (m == Complex(1.0, 0.0)) {
    // No scatterer: every coefficient is zero. Keep the m -> 1 limit shape for Phase().
    MieCoefficients shape = Series(Complex(1.0 + kShapeOffset, 0.0), x);
    shape.amplitude_scale = 0;
    const double g = shape.result.g;
    const int terms = shape.result.terms;
    shape.result = MieResult{};
    shape.result.g = g;
    shape.result.terms = terms;
    return shape;
  }
  MieCoefficients c = Series(m, x);
  if (!(c.result.qsca > kTinyQsca)) {
    // Q_sca underflowed (|m - 1| and x both tiny): efficiencies stay, the shape is the limit.
    const Complex dir = (m - 1.0) / std::abs(m - 1.0);
    MieCoefficients shape = Series(1.0 + kShapeOffset * dir, x);
    shape.amplitude_scale = 0;
    const double g = shape.result.g;
    shape.result = c.result;
    shape.result.g = g;
    c = std::move(shape);
  }
  WEFT_RETURN_IF_ERROR(CheckFinite(c.result));
  return c;
}

StatusOr<MieResult> Compute(std::complex<double> m, double x) {
  WEFT_RETURN_IF_ERROR(ValidateMieInput(m, x));
  if (m != Complex(1.0, 0.0)) {
    // The common case without storing the coefficients (no allocation).
    const MieResult r = Series(m, x, nullptr);
    if (r.qsca > kTinyQsca) {
      WEFT_RETURN_IF_ERROR(CheckFinite(r));
      return r;
    }
  }
  // m = 1, or Q_sca underflowing: g comes from the m -> 1 limit shape (ComputeCoefficients).
  auto c = ComputeCoefficients(m, x);
  if (!c.ok()) return c.status();
  return c->result;
}

StatusOr<MieAngular> ComputeAngular(std::complex<double> m, double x, const std::vector<double>& mus) {
  for (size_t i = 0; i < mus.size(); ++i) {
    if (!(mus[i] >= -1.0 && mus[i] <= 1.0)) {
      return InvalidArgument("mus[" + std::to_string(i) + "]", "must be in [-1, 1], got " + Num(mus[i]));
    }
  }
  auto c = ComputeCoefficients(m, x);
  if (!c.ok()) return c.status();
  MieAngular out;
  out.result = c->result;
  out.amplitudes.reserve(mus.size());
  out.phase.reserve(mus.size());
  // p from the amplitudes just computed (one angular sum per mu instead of two), except in the
  // m -> 1 limit where the amplitudes are zero and the shape lives in the coefficients.
  const bool direct = c->amplitude_scale == 1 && c->result.qsca > 0;
  const double inv_norm = direct ? 1.0 / (kTwoPi * x * x * c->result.qsca) : 0.0;
  for (double mu : mus) {
    const Amplitudes a = c->AmplitudesAt(mu);
    out.amplitudes.push_back(a);
    out.phase.push_back(direct ? (std::norm(a.s1) + std::norm(a.s2)) * inv_norm : c->Phase(mu));
  }
  return out;
}

StatusOr<std::complex<double>> ParseComplexIndex(const std::string& text) {
  const std::string field = "m";
  if (text.empty()) return InvalidArgument(field, "is empty; expected e.g. 1.55+0.01i");
  auto parse = [](const std::string& s, double* v) {
    if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
    char* end = nullptr;
    errno = 0;
    *v = std::strtod(s.c_str(), &end);
    return end != s.c_str() && *end == '\0' && errno != ERANGE && std::isfinite(*v);
  };
  // The sign that separates real and imaginary parts: the last + or - not at the start and not
  // part of an exponent.
  size_t split = std::string::npos;
  for (size_t i = 1; i < text.size(); ++i) {
    if ((text[i] == '+' || text[i] == '-') && text[i - 1] != 'e' && text[i - 1] != 'E') split = i;
  }
  const char last = text.back();
  const bool has_imag = (last == 'i' || last == 'j');
  double re = 0, im = 0;
  if (!has_imag) {
    if (split != std::string::npos || !parse(text, &re)) {
      return InvalidArgument(field, "'" + text + "' is not a number or n+ki (e.g. 1.55+0.01i)");
    }
    return Complex(re, 0.0);
  }
  if (split == std::string::npos) {
    return InvalidArgument(field, "'" + text + "' has no real part; expected n+ki (e.g. 1.55+0.01i)");
  }
  const std::string re_text = text.substr(0, split);
  std::string im_text = text.substr(split, text.size() - split - 1);
  if (im_text == "+" || im_text == "-") im_text += "1";  // "1.5+i"
  if (!parse(re_text, &re)) {
    return InvalidArgument(field, "real part '" + re_text + "' of '" + text + "' is not a finite number");
  }
  if (!parse(im_text, &im)) {
    return InvalidArgument(field, "imaginary part '" + im_text + "' of '" + text + "' is not a finite number");
  }
  return Complex(re, im);
}

}  // namespace weft::mie
