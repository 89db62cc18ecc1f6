// A tracer's exits binned per photon, for the tracer's statistical tests (forced_roulette_test,
// forced_lattice_test): photons in a perpendicular beam (uniform impact parameter) through
// ThreadTracer::Trace, their exits binned by exit position psi (12 bins), |wo.z| (3 bins) and band,
// with per-photon totals so that every bin has an honest standard error.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/optics/fresnel.h"
#include "core/thread/tracer.h"

namespace weft::thread::testing {

// Per-photon tallies of the exits of `photons` photons entering a thread in a perpendicular beam
// (uniform impact parameter), binned by exit position psi (12 bins), |wo.z| (3 bins) and band:
// mean and standard error per bin over photons.
struct Binned {
  std::vector<double> mean, se;              // per bin (psi, |wo.z|, band)
  std::vector<double> total_mean, total_se;  // per band: all exits of a photon
  double records_per_photon = 0;
  double max_weight = 0;                     // largest band weight of any record
  TraceCounters counters;
};

constexpr int kPsiBins = 12, kZBins = 3;

inline Binned TraceBinned(const ThreadTracer& tr, uint64_t seed, int photons, int forced, double tau) {
  const size_t K = tr.bands(), nb = kPsiBins * kZBins * K;
  std::vector<double> s1(nb), s2(nb), cur(nb), scratch(6 * K), absorbed(K), t1(K), t2(K);
  double max_weight = 0;
  TraceCounters counters;
  Rng rng(seed, 0, 0);
  const double R = tr.radius();
  uint64_t records = 0;
  for (int p = 0; p < photons; ++p) {
    std::fill(cur.begin(), cur.end(), 0.0);
    const double b = R * (2 * rng.Uniform() - 1), x0 = std::sqrt(R * R - b * b);
    const Vec3 n(x0 / R, b / R, 0), wi(1, 0, 0);
    const double F = FresnelDielectric(Dot(wi, n), tr.n_host());
    Vec3 d;
    if (Refract(wi, n, tr.n_host(), &d)) {
      tr.Trace(x0, b, Normalize(d), 1 - F, rng, scratch.data(), absorbed.data(), &counters,
               [&](double psi, const Vec3& wo, const double* w, int) {
                 ++records;
                 const int ip = std::min(kPsiBins - 1, static_cast<int>(psi / kTwoPi * kPsiBins));
                 const int iz = std::min(kZBins - 1, static_cast<int>(std::abs(wo.z) * kZBins));
                 double wmax = 0;
                 for (size_t k = 0; k < K; ++k) {
                   cur[(ip * kZBins + iz) * K + k] += w[k];
                   wmax = std::max(wmax, w[k]);
                 }
                 max_weight = std::max(max_weight, wmax);
               },
               forced, tau);
    }
    for (size_t i = 0; i < nb; ++i) {
      s1[i] += cur[i];
      s2[i] += cur[i] * cur[i];
    }
    for (size_t k = 0; k < K; ++k) {
      double t = 0;
      for (size_t i = k; i < nb; i += K) t += cur[i];
      t1[k] += t;
      t2[k] += t * t;
    }
  }
  Binned out;
  out.mean.resize(nb);
  out.se.resize(nb);
  const double N = photons;
  for (size_t i = 0; i < nb; ++i) {
    out.mean[i] = s1[i] / N;
    out.se[i] = std::sqrt(std::max(0.0, s2[i] / N - out.mean[i] * out.mean[i]) / (N - 1));
  }
  for (size_t k = 0; k < K; ++k) {
    out.total_mean.push_back(t1[k] / N);
    out.total_se.push_back(std::sqrt(std::max(0.0, t2[k] / N - Sqr(t1[k] / N)) / (N - 1)));
  }
  out.records_per_photon = static_cast<double>(records) / N;
  out.max_weight = max_weight;
  out.counters = counters;
  return out;
}

// Two-sided normal quantile: z with P(|Z| > z) = p (bisection on erfc).
inline double TwoSidedZ(double p) {
  double lo = 0, hi = 40;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace weft::thread::testing
