// Helpers shared by the phase-function tests: a quadrature independent of the code under test,
// bins that resolve forward peaks, and a chi-square / mean-cosine check of a sampler.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/base/rng.h"
#include "core/medium/phase.h"
#include "tests/support/stats.h"

namespace weft::testing {

// Adaptive Simpson on [a, b].
inline double AdaptiveSimpson(const std::function<double(double)>& f, double a, double b, double fa,
                              double fm, double fb, double whole, double tol, int depth) {
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
  if (depth <= 0 || std::fabs(left + right - whole) <= 15 * tol) {
    return left + right + (left + right - whole) / 15;
  }
  return AdaptiveSimpson(f, a, m, fa, flm, fm, left, tol / 2, depth - 1) +
         AdaptiveSimpson(f, m, b, fm, frm, fb, right, tol / 2, depth - 1);
}

// Bin edges in mu that resolve peaks at both poles: log-spaced in 1 + mu from 1e-12 to 0.1,
// uniform in mu over [-0.9, 0.9], log-spaced in 1 - mu from 0.1 down to 1e-12.
inline std::vector<double> PeakResolvingEdges(int log_bins = 44, int uniform_bins = 36) {
  std::vector<double> e{-1.0};
  for (int j = 0; j < log_bins; ++j) e.push_back(-1.0 + std::pow(10.0, -12.0 + 11.0 * j / (log_bins - 1)));
  for (int i = 1; i <= uniform_bins; ++i) e.push_back(-0.9 + 1.8 * i / uniform_bins);
  for (int j = 1; j < log_bins; ++j) e.push_back(1.0 - std::pow(10.0, -1.0 - 11.0 * j / (log_bins - 1)));
  e.push_back(1.0);
  return e;
}

// 2 pi * integral of p over [-1, 1], with pieces crowded at the poles so that peaks are found.
inline double IntegrateOverSphere(const std::function<double(double)>& p) {
  std::vector<double> cuts{-1.0};
  for (int k = 14; k >= 1; --k) cuts.push_back(-1.0 + std::pow(10.0, -k));
  for (int k = 1; k <= 14; ++k) cuts.push_back(1.0 - std::pow(10.0, -k));
  cuts.push_back(1.0);
  std::sort(cuts.begin(), cuts.end());
  double sum = 0;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1], fa = p(a), fb = p(b), fm = p(0.5 * (a + b));
    const double whole = (b - a) / 6 * (fa + 4 * fm + fb);
    sum += AdaptiveSimpson(p, a, b, fa, fm, fb, whole, 1e-13, 40);
  }
  return 2 * M_PI * sum;
}

struct SamplerCheck {
  Chi2Result chi2;
  double mean = 0, stderr_mean = 0;
};

// Draws n cos theta samples with a fixed seed, bins them on `edges` and compares with the expected
// counts n * (cdf(e[k+1]) - cdf(e[k])). Also returns the sample mean and its standard error.
inline SamplerCheck CheckSampler(const PhaseFunction& phase, const std::function<double(double)>& cdf,
                                 const std::vector<double>& edges, int n, uint64_t seed) {
  Rng rng(seed, 0, 0);
  std::vector<double> obs(edges.size() - 1, 0.0), exp(edges.size() - 1, 0.0);
  double s1 = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double mu = phase.SampleCosTheta(rng.Uniform());
    s1 += mu;
    s2 += mu * mu;
    size_t k = std::upper_bound(edges.begin(), edges.end(), mu) - edges.begin();
    k = std::min(std::max<size_t>(k, 1), edges.size() - 1) - 1;
    obs[k] += 1;
  }
  for (size_t k = 0; k + 1 < edges.size(); ++k) exp[k] = n * (cdf(edges[k + 1]) - cdf(edges[k]));
  SamplerCheck c;
  c.chi2 = Chi2Test(obs, exp);
  c.mean = s1 / n;
  const double var = std::max(0.0, s2 / n - c.mean * c.mean);
  c.stderr_mean = std::sqrt(var / n);
  return c;
}

}  // namespace weft::testing
