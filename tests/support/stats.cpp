#include "tests/support/stats.h"

#include <cmath>
#include <cstdio>

namespace weft::testing {
namespace {

// Series for P(a, x), valid for x < a + 1 (Numerical Recipes 6.2, written afresh).
double GammaPSeries(double a, double x) {
  double sum = 1.0 / a, term = sum;
  for (int n = 1; n < 100000; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Continued fraction for Q(a, x), valid for x >= a + 1 (modified Lentz).
double GammaQContinuedFraction(double a, double x) {
  const double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1 / d;
    double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1) < 1e-16) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double GammaQ(double a, double x) {
  if (x <= 0) return 1.0;
  if (x < a + 1) return 1.0 - GammaPSeries(a, x);
  return GammaQContinuedFraction(a, x);
}

double SidakAlpha(double alpha, int n) { return 1.0 - std::pow(1.0 - alpha, 1.0 / n); }

std::string Chi2Result::ToString() const {
  char buf[128];
  std::snprintf(buf, sizeof buf, "chi2 = %.4g with %d dof, p = %.4g", statistic, dof, p_value);
  return buf;
}

Chi2Result Chi2Test(const std::vector<double>& observed, const std::vector<double>& expected,
                    double min_expected) {
  Chi2Result r;
  double pool_obs = 0, pool_exp = 0;
  int cells = 0;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] <= 0) {
      if (observed[i] > 0) {
        r.statistic = INFINITY;
        r.p_value = 0;
        r.dof = 0;
        return r;
      }
      continue;
    }
    if (expected[i] < min_expected) {
      pool_obs += observed[i];
      pool_exp += expected[i];
      if (pool_exp >= min_expected) {
        r.statistic += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        ++cells;
        pool_obs = pool_exp = 0;
      }
      continue;
    }
    r.statistic += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++cells;
  }
  if (pool_exp > 0) {
    r.statistic += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
    ++cells;
  }
  r.dof = cells - 1;
  r.p_value = r.dof > 0 ? GammaQ(0.5 * r.dof, 0.5 * r.statistic) : 1.0;
  return r;
}

}  // namespace weft::testing
