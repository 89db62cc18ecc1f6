// Small numerical helpers: safe versions of sqrt/acos that clamp tiny round-off but catch real
// domain errors in debug builds, a cancellation-free quadratic, and constants.
#pragma once

#include <cassert>
#include <cmath>
#include <numbers>
#include <utility>

namespace weft {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kInvPi = 1.0 / std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kFourPi = 4.0 * std::numbers::pi;

template <typename T>
constexpr T Sqr(T v) { return v * v; }

inline double Clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// sqrt of a value that may be slightly negative through round-off.
inline double SafeSqrt(double v) {
  assert(v >= -1e-9);
  return std::sqrt(v > 0 ? v : 0.0);
}
inline double SafeAcos(double v) {
  assert(v >= -1.0001 && v <= 1.0001);
  return std::acos(Clamp(v, -1.0, 1.0));
}
inline double SafeAsin(double v) {
  assert(v >= -1.0001 && v <= 1.0001);
  return std::asin(Clamp(v, -1.0, 1.0));
}

// a*b - c*d without catastrophic cancellation (Kahan's algorithm with one FMA).
inline double DifferenceOfProducts(double a, double b, double c, double d) {
  const double cd = c * d;
  const double err = std::fma(-c, d, cd);
  const double dop = std::fma(a, b, -cd);
  return dop + err;
}

// Real roots of a t^2 + b t + c = 0, t0 <= t1, computed without cancellation
// (Numerical Recipes' q form). Returns false if there are none (or a == 0 and b == 0).
inline bool SolveQuadratic(double a, double b, double c, double* t0, double* t1) {
  if (a == 0) {
    if (b == 0) return false;
    *t0 = *t1 = -c / b;
    return true;
  }
  const double disc = DifferenceOfProducts(b, b, 4 * a, c);
  if (disc < 0) return false;
  const double root = std::sqrt(disc);
  const double q = (b < 0) ? -0.5 * (b - root) : -0.5 * (b + root);
  if (q == 0) {
    *t0 = *t1 = 0;
    return true;
  }
  *t0 = q / a;
  *t1 = c / q;
  if (*t0 > *t1) std::swap(*t0, *t1);
  return true;
}

}  // namespace weft
