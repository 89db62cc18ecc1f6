#include "core/thread/band_math.h"

#include <cstring>

#include "core/thread/vec4.h"

// The 32-byte vector type is only passed between always-inlined helpers (no ABI crossing).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace weft::thread {
namespace {

typedef double V4 __attribute__((vector_size(32)));
typedef long long I4 __attribute__((vector_size(32)));

// Bands i..i+3 of p (full groups only; the tail of an array is done lane by lane with the same
// operations, see Exp below: element moves between vector registers would be needed otherwise,
// and valgrind 3.19 cannot run some of them).
[[gnu::always_inline]] inline V4 Load(const double* p, size_t i) {
  V4 v;
  std::memcpy(&v, p + i, sizeof(v));
  return v;
}

[[gnu::always_inline]] inline void Store(double* p, size_t i, const V4& v) {
  std::memcpy(p + i, &v, sizeof(v));
}

[[gnu::always_inline]] inline V4 Splat(double x) { return V4{x, x, x, x}; }

[[gnu::always_inline]] inline double Sum(const V4& s) { return (s[0] + s[1]) + (s[2] + s[3]); }

[[gnu::always_inline]] inline double Max(const V4& m) {
  const double a = m[0] > m[1] ? m[0] : m[1], b = m[2] > m[3] ? m[2] : m[3];
  return a > b ? a : b;
}

[[gnu::always_inline]] inline V4 MaxV(const V4& a, const V4& b) { return a > b ? a : b; }
[[gnu::always_inline]] inline double MaxV(double a, double b) { return a > b ? a : b; }

// The same code for four lanes (T = V4, I = I4) and for one (T = double, I = long long).
template <class T>
[[gnu::always_inline]] inline T Fill(double x) {
  if constexpr (sizeof(T) == sizeof(double)) {
    return x;
  } else {
    return Splat(x);
  }
}
template <class I, class T>
[[gnu::always_inline]] inline I Bits(const T& x) {
  I i;
  std::memcpy(&i, &x, sizeof(i));
  return i;
}

// exp of one or four lanes (see the header), the same IEEE operations in every lane. Constants:
// ln 2 = kLn2Hi + kLn2Lo with kLn2Hi having 21 trailing zero bits in its significand (n * kLn2Hi
// is exact for |n| < 2^21); kShift = 1.5 * 2^52 rounds a double of magnitude < 2^51 to an integer
// held in its low significand bits.
template <class T, class I>
[[gnu::always_inline]] inline T Exp(const T& x_in) {
  constexpr double kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3FE62E42FEE00000
  constexpr double kLn2Lo = 1.90821492927058770002e-10;  // ln 2 - kLn2Hi
  constexpr double kShift = 6755399441055744.0;           // 1.5 * 2^52
  // Clamp (NaN passes through: both comparisons are false): below -746 the result rounds to 0,
  // above 710 it overflows to +inf, and n stays in [-1076, 1024].
  T x = x_in;
  x = x < Fill<T>(-746.0) ? Fill<T>(-746.0) : x;
  x = x > Fill<T>(710.0) ? Fill<T>(710.0) : x;
  const T shift = Fill<T>(kShift);
  const T kn = x * Fill<T>(kLog2e) + shift;
  const T n = kn - shift;  // round(x / ln 2), exact integer
  const T r = (x - n * Fill<T>(kLn2Hi)) - n * Fill<T>(kLn2Lo);
  // Taylor polynomial of degree 13 (coefficients 1 / k!): exp(r) = 1 + (r + r^2 P(r)), P of
  // degree 11 in Estrin's form (pairs c_2j + c_2j+1 r combined with r^2, r^4, r^8: a dependency
  // chain of ~10 operations instead of Horner's 26, so consecutive band groups overlap in the
  // pipeline); the 1 is added last, which keeps the rounding error below ~1 ulp.
  const T r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const T q0 = Fill<T>(1.0 / 2.0) + Fill<T>(1.0 / 6.0) * r;
  const T q1 = Fill<T>(1.0 / 24.0) + Fill<T>(1.0 / 120.0) * r;
  const T q2 = Fill<T>(1.0 / 720.0) + Fill<T>(1.0 / 5040.0) * r;
  const T q3 = Fill<T>(1.0 / 40320.0) + Fill<T>(1.0 / 362880.0) * r;
  const T q4 = Fill<T>(1.0 / 3628800.0) + Fill<T>(1.0 / 39916800.0) * r;
  const T q5 = Fill<T>(1.0 / 479001600.0) + Fill<T>(1.0 / 6227020800.0) * r;
  const T s0 = q0 + q1 * r2, s1 = q2 + q3 * r2, s2 = q4 + q5 * r2;
  const T poly = (s0 + s1 * r4) + s2 * r8;
  const T p = Fill<T>(1.0) + (r + r2 * poly);
  // 2^n = 2^n1 2^n2 with n1 = round(n / 2), n2 = n - n1 (both in [-538, 512]: normal numbers).
  const T n1 = (n * Fill<T>(0.5) + shift) - shift;
  const T n2 = n - n1;
  const I shift_bits = Bits<I>(shift);
  const I e1 = (Bits<I>(T(n1 + shift)) - shift_bits + 1023LL) << 52;
  const I e2 = (Bits<I>(T(n2 + shift)) - shift_bits + 1023LL) << 52;
  return (p * Bits<T>(e1)) * Bits<T>(e2);
}

[[gnu::always_inline]] inline V4 Exp4(const V4& x) { return Exp<V4, I4>(x); }
[[gnu::always_inline]] inline double Exp1(double x) { return Exp<double, long long>(x); }

// ForcedRatioBound's floor of its denominators (loaded from memory, not built in registers: the
// lane moves GCC uses for such vector constants are among those valgrind 3.19 cannot run). A
// denominator is >= its own band's r_i, so the floor matters only for r_i < 1e-300 (a band whose
// weight has vanished), where it lowers that band's term (the roulette stays unbiased, see tracer.h).
alignas(32) constexpr double kTinyDen[4] = {1e-300, 1e-300, 1e-300, 1e-300};

// Every kernel is compiled twice: for the baseline x86-64 (SSE2) and for AVX2, and the table of the
// CPU's best is picked once at load time (on other architectures: the baseline only). Both give
// the same bits (see the header); band_math_test checks it. Groups of four bands in vectors, the
// last n % 4 bands one by one with the same operations; sums: the four lanes combined, then the
// tail bands in order.
#define WEFT_BAND_KERNELS(TARGET, NAME)                                                             \
  TARGET void NAME##ExpArray(const double* x, double* out, size_t n) {                            \
    const size_t n4 = n & ~size_t{3};                                                              \
    for (size_t i = 0; i < n4; i += 4) Store(out, i, Exp4(Load(x, i)));                            \
    for (size_t i = n4; i < n; ++i) out[i] = Exp1(x[i]);                                           \
  }                                                                                                \
  TARGET double NAME##MulExpSum(double* r, const double* c, double s, const double* f, size_t n) { \
    const size_t n4 = n & ~size_t{3};                                                              \
    V4 sum = Splat(0.0);                                                                           \
    const V4 vs = Splat(s);                                                                        \
    for (size_t i = 0; i < n4; i += 4) {                                                           \
      const V4 v = Load(r, i) * (Exp4(Load(c, i) * vs) * Load(f, i));                             \
      Store(r, i, v);                                                                              \
      sum += v;                                                                                    \
    }                                                                                              \
    double total = Sum(sum);                                                                       \
    for (size_t i = n4; i < n; ++i) {                                                              \
      r[i] = r[i] * (Exp1(c[i] * s) * f[i]);                                                       \
      total += r[i];                                                                               \
    }                                                                                              \
    return total;                                                                                  \
  }                                                                                                \
  TARGET void NAME##AddProducts(double* acc, const double* a, const double* q, const double* r,   \
                                double scale, size_t n) {                                          \
    const size_t n4 = n & ~size_t{3};                                                              \
    const V4 vs = Splat(scale);                                                                    \
    for (size_t i = 0; i < n4; i += 4)                                                             \
      Store(acc, i, Load(acc, i) + Load(a, i) * Load(q, i) * Load(r, i) * vs);                     \
    for (size_t i = n4; i < n; ++i) acc[i] = acc[i] + a[i] * q[i] * r[i] * scale;                  \
  }                                                                                                \
  TARGET SumMax NAME##CollisionUpdate(double* r, double* a, const double* alb, const double* v0,  \
                                      const double* v1, double t, double inv_h, size_t n) {       \
    const size_t n4 = n & ~size_t{3};                                                              \
    V4 sum = Splat(0.0), mx = Splat(0.0);                                                          \
    const V4 u = Splat(1.0 - t), vt = Splat(t), vi = Splat(inv_h);                                 \
    for (size_t i = 0; i < n4; i += 4) {                                                           \
      const V4 rn = Load(r, i) * ((Load(v0, i) * u + Load(v1, i) * vt) * vi);                      \
      const V4 an = Load(a, i) * Load(alb, i);                                                     \
      Store(r, i, rn);                                                                             \
      Store(a, i, an);                                                                             \
      sum += rn;                                                                                   \
      mx = MaxV(mx, an * rn);                                                                      \
    }                                                                                              \
    SumMax out{Sum(sum), Max(mx)};                                                                 \
    for (size_t i = n4; i < n; ++i) {                                                              \
      r[i] = r[i] * ((v0[i] * (1.0 - t) + v1[i] * t) * inv_h);                                     \
      a[i] = a[i] * alb[i];                                                                        \
      out.sum += r[i];                                                                             \
      out.max = MaxV(out.max, a[i] * r[i]);                                                        \
    }                                                                                              \
    return out;                                                                                    \
  }                                                                                                \
  TARGET SumMax NAME##ForcedRatios(const double* r, const double* a, const double* v0,            \
                                   const double* v1, double t, double inv_h, double* rf,          \
                                   size_t n) {                                                     \
    const size_t n4 = n & ~size_t{3};                                                              \
    V4 sum = Splat(0.0), mx = Splat(0.0);                                                          \
    const V4 u = Splat(1.0 - t), vt = Splat(t), vi = Splat(inv_h);                                 \
    for (size_t i = 0; i < n4; i += 4) {                                                           \
      const V4 v = Load(r, i) * (Load(v0, i) * u + Load(v1, i) * vt) * vi;                         \
      Store(rf, i, v);                                                                             \
      sum += v;                                                                                    \
      mx = MaxV(mx, Load(a, i) * v);                                                               \
    }                                                                                              \
    SumMax out{Sum(sum), Max(mx)};                                                                 \
    for (size_t i = n4; i < n; ++i) {                                                              \
      rf[i] = r[i] * (v0[i] * (1.0 - t) + v1[i] * t) * inv_h;                                      \
      out.sum += rf[i];                                                                            \
      out.max = MaxV(out.max, a[i] * rf[i]);                                                       \
    }                                                                                              \
    return out;                                                                                    \
  }                                                                                                \
  TARGET void NAME##ExpWeights(const double* a, const double* rf, const double* c, double s,       \
                               double scale, double* w, size_t n) {                                \
    const size_t n4 = n & ~size_t{3};                                                              \
    const V4 vs = Splat(s), vsc = Splat(scale);                                                    \
    for (size_t i = 0; i < n4; i += 4)                                                             \
      Store(w, i, Load(a, i) * Load(rf, i) * Exp4(Load(c, i) * vs) * vsc);                         \
    for (size_t i = n4; i < n; ++i) w[i] = a[i] * rf[i] * Exp1(c[i] * s) * scale;                  \
  }                                                                                                \
  TARGET double NAME##ForcedRatioBound(const double* r, const double* a, const double* grp,        \
                                       const double* own, size_t gs, size_t n) {                   \
    const size_t n4 = n & ~size_t{3}, ng = (n + gs - 1) / gs;                                      \
    double sg[64];                                                                                 \
    for (size_t g = 0; g < ng; ++g) {                                                              \
      double s = 0;                                                                                \
      for (size_t j = g * gs; j < n && j < (g + 1) * gs; ++j) s += r[j];                           \
      sg[g] = s;                                                                                   \
    }                                                                                              \
    V4 mx = Splat(0.0);                                                                            \
    for (size_t i = 0; i < n4; i += 4) {                                                           \
      V4 den = Splat(0.0);                                                                         \
      for (size_t g = 0; g < ng; ++g) den += Load(grp + g * n, i) * Splat(sg[g]);                  \
      den = MaxV((den - Load(own, i) * Load(r, i)) + Load(r, i), Load(kTinyDen, 0));             \
      mx = MaxV(mx, (Load(a, i) * Load(r, i)) / den);                                              \
    }                                                                                              \
    double out = Max(mx);                                                                          \
    for (size_t i = n4; i < n; ++i) {                                                              \
      double den = 0;                                                                              \
      for (size_t g = 0; g < ng; ++g) den += grp[g * n + i] * sg[g];                               \
      den = MaxV((den - own[i] * r[i]) + r[i], kTinyDen[0]);                                       \
      out = MaxV(out, (a[i] * r[i]) / den);                                                        \
    }                                                                                              \
    return out;                                                                                    \
  }                                                                                                \
  const BandKernels k##NAME##Kernels = {NAME##ExpArray,        NAME##MulExpSum,    NAME##AddProducts, \
                                        NAME##CollisionUpdate, NAME##ForcedRatios, NAME##ExpWeights, \
                                        NAME##ForcedRatioBound};

WEFT_BAND_KERNELS(, Portable)
#if defined(__x86_64__)
WEFT_BAND_KERNELS([[gnu::target("avx2")]], Avx2)
#endif
#undef WEFT_BAND_KERNELS

// A function-local static: safe whatever the order of static initialisation.
const BandKernels& Best() {
  static const BandKernels* const best = WEFT_VEC4_PICK(&kAvx2Kernels, &kPortableKernels);
  return *best;
}

}  // namespace

namespace internal {
const BandKernels& PortableBandKernels() { return kPortableKernels; }
const BandKernels* Avx2BandKernels() { return WEFT_VEC4_PICK(&kAvx2Kernels, nullptr); }
}  // namespace internal

void ExpArray(const double* x, double* out, size_t n) { Best().exp_array(x, out, n); }
double MulExpSum(double* r, const double* c, double s, const double* f, size_t n) {
  return Best().mul_exp_sum(r, c, s, f, n);
}
void AddProducts(double* acc, const double* a, const double* q, const double* r, double scale,
                 size_t n) {
  Best().add_products(acc, a, q, r, scale, n);
}
SumMax CollisionUpdate(double* r, double* a, const double* alb, const double* v0, const double* v1,
                       double t, double inv_h, size_t n) {
  return Best().collision_update(r, a, alb, v0, v1, t, inv_h, n);
}
SumMax ForcedRatios(const double* r, const double* a, const double* v0, const double* v1, double t,
                    double inv_h, double* rf, size_t n) {
  return Best().forced_ratios(r, a, v0, v1, t, inv_h, rf, n);
}
void ExpWeights(const double* a, const double* rf, const double* c, double s, double scale,
                double* w, size_t n) {
  Best().exp_weights(a, rf, c, s, scale, w, n);
}

double ForcedRatioBound(const double* r, const double* a, const double* grp, const double* own,
                        size_t gs, size_t n) {
  return Best().forced_ratio_bound(r, a, grp, own, gs, n);
}

}  // namespace weft::thread
