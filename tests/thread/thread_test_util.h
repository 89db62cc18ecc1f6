// Shared helpers for the thread-engine tests: small media and z-score summaries.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/phase.h"
#include "core/thread/thread_job.h"

namespace weft::thread::testing {

inline ThreadBand HgBand(double wl, double sigma_s, double sigma_a, double g) {
  ThreadBand b;
  b.wavelength_nm = wl;
  b.sigma_s = sigma_s;
  b.sigma_a = sigma_a;
  b.phase = std::make_shared<HenyeyGreensteinPhase>(g);
  return b;
}

inline ThreadModel OneBandModel(double radius, double sigma_s, double sigma_a, double g, double n = 1.557) {
  ThreadModel m;
  m.radius_um = radius;
  m.n_host = n;
  m.bands = {HgBand(550, sigma_s, sigma_a, g)};
  return m;
}

// Summary of z = (a - b) / sqrt(sa^2 + sb^2) over cells where both have an error.
struct ZSummary {
  int n = 0;
  double mean_z2 = 0, max_abs_z = 0;
  int over3 = 0;
  std::string ToString() const {
    return "cells=" + std::to_string(n) + " mean z^2=" + std::to_string(mean_z2) +
           " max|z|=" + std::to_string(max_abs_z) + " |z|>3: " + std::to_string(over3);
  }
};

inline ZSummary Compare(const std::vector<double>& a, const std::vector<double>& sa,
                        const std::vector<double>& b, const std::vector<double>& sb,
                        double min_rel_se_ok = 0.5) {
  ZSummary z;
  double acc = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double s = std::sqrt(sa[i] * sa[i] + sb[i] * sb[i]);
    if (!(s > 0)) continue;
    // Cells with very few counts have unreliable errors: skip those whose relative error is large.
    if (sa[i] > min_rel_se_ok * a[i] || sb[i] > min_rel_se_ok * b[i]) continue;
    const double zi = (a[i] - b[i]) / s;
    acc += zi * zi;
    z.max_abs_z = std::max(z.max_abs_z, std::abs(zi));
    if (std::abs(zi) > 3) z.over3++;
    z.n++;
  }
  z.mean_z2 = z.n ? acc / z.n : 0;
  return z;
}

// R, T and A of two independent runs per inclination and band, within 4 sigma.
inline void ExpectFractionsAgree(const ThreadResult& x, const ThreadResult& y) {
  ASSERT_EQ(x.fractions.size(), y.fractions.size());
  for (size_t i = 0; i < x.fractions.size(); ++i) {
    const FractionRow &a = x.fractions[i], &b = y.fractions[i];
    EXPECT_LT(std::abs(a.reflected - b.reflected), 4 * std::hypot(a.reflected_se, b.reflected_se))
        << a.alpha_lo_deg << " " << a.wavelength_nm;
    EXPECT_LT(std::abs(a.transmitted - b.transmitted), 4 * std::hypot(a.transmitted_se, b.transmitted_se))
        << a.alpha_lo_deg << " " << a.wavelength_nm;
    EXPECT_LT(std::abs(a.absorbed - b.absorbed), 4 * std::hypot(a.absorbed_se, b.absorbed_se))
        << a.alpha_lo_deg << " " << a.wavelength_nm;
  }
}

}  // namespace weft::thread::testing
