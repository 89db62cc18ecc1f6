// Shared checks of the hard-case suite (docs/stability.md): every output finite and non-negative,
// energy conserved within the error, and bit-identical results on 1 and 2 worker threads.
#pragma once

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/medium/phase.h"
#include "core/thread/thread_job.h"

namespace weft::stability {

inline thread::ThreadBand Band(double wl, double sigma_s, double sigma_a, double g) {
  thread::ThreadBand b;
  b.wavelength_nm = wl;
  b.sigma_s = sigma_s;
  b.sigma_a = sigma_a;
  b.phase = std::make_shared<HenyeyGreensteinPhase>(g);
  return b;
}

// A small beam-estimator job: one band, volume only, coarse grid (30-degree cells).
inline thread::ThreadJob SmallJob(double radius, double sigma_s, double sigma_a, double g, double n_host,
                                  uint64_t photons) {
  thread::ThreadJob job;
  job.model.radius_um = radius;
  job.model.n_host = n_host;
  job.model.surface.index = n_host;
  job.model.bands = {Band(550, sigma_s, sigma_a, g)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.accuracy.photons = photons;
  job.photons_per_batch = 512;
  job.strata = 8;
  job.seed = 17;
  return job;
}

inline bool AllFiniteNonNegative(const std::vector<double>& v, std::string* where) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!(std::isfinite(v[i]) && v[i] >= 0)) {
      *where = "[" + std::to_string(i) + "] = " + std::to_string(v[i]);
      return false;
    }
  return true;
}

// Every table value and error finite and >= 0; every fraction row finite, R, T >= 0, R + T + A = 1
// by bookkeeping, and A >= -4 standard errors (A = 1 - R - T is an estimate: it may dip below 0 by
// noise where it is ~0; 4 sigma).
inline void ExpectSaneResult(const thread::ThreadResult& r, const std::string& what) {
  std::string where;
  EXPECT_TRUE(AllFiniteNonNegative(r.volume, &where)) << what << ": volume" << where;
  EXPECT_TRUE(AllFiniteNonNegative(r.volume_se, &where)) << what << ": volume_se" << where;
  EXPECT_TRUE(AllFiniteNonNegative(r.surface, &where)) << what << ": surface" << where;
  EXPECT_TRUE(AllFiniteNonNegative(r.cross_section, &where)) << what << ": cross_section" << where;
  EXPECT_TRUE(AllFiniteNonNegative(r.cross_section_se, &where)) << what << ": cross_section_se" << where;
  EXPECT_TRUE(std::isfinite(r.volume_error) && r.volume_error >= 0) << what << ": " << r.volume_error;
  EXPECT_TRUE(std::isfinite(r.total_error) && r.total_error >= 0) << what << ": " << r.total_error;
  for (const thread::FractionRow& f : r.fractions) {
    const std::string row = what + " alpha [" + std::to_string(f.alpha_lo_deg) + ", " +
                            std::to_string(f.alpha_hi_deg) + "]";
    for (double v : {f.reflected, f.reflected_se, f.reflected_specular, f.transmitted, f.transmitted_se,
                     f.absorbed_se, f.absorbed_tallied, f.absorbed_tallied_se})
      EXPECT_TRUE(std::isfinite(v) && v >= 0) << row << ": " << v;
    EXPECT_TRUE(std::isfinite(f.absorbed)) << row;
    if (f.photons == 0) continue;
    EXPECT_NEAR(f.reflected + f.transmitted + f.absorbed, 1.0, 1e-12) << row;
    EXPECT_GE(f.absorbed, -4 * f.absorbed_se) << row;
  }
}

inline bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Runs the job on 1 and on 2 worker threads; both must succeed with bit-identical tables, fractions
// and counters. Returns the 1-thread result.
inline thread::ThreadResult RunOnOneAndTwoThreads(thread::ThreadJob job, const std::string& what) {
  job.threads = 1;
  auto a = thread::RunThreadJob(job);
  job.threads = 2;
  auto b = thread::RunThreadJob(job);
  EXPECT_TRUE(a.ok()) << what << ": " << a.status().ToString();
  EXPECT_TRUE(b.ok()) << what << ": " << b.status().ToString();
  if (!a.ok() || !b.ok()) return {};
  EXPECT_TRUE(SameBits(a->volume, b->volume)) << what;
  EXPECT_TRUE(SameBits(a->volume_se, b->volume_se)) << what;
  EXPECT_TRUE(SameBits(a->cross_section, b->cross_section)) << what;
  EXPECT_EQ(a->fractions.size(), b->fractions.size());
  for (size_t i = 0; i < a->fractions.size() && i < b->fractions.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(&a->fractions[i].reflected, &b->fractions[i].reflected, sizeof(double))) << what;
    EXPECT_EQ(0, std::memcmp(&a->fractions[i].absorbed_tallied, &b->fractions[i].absorbed_tallied, sizeof(double)))
        << what;
  }
  EXPECT_EQ(a->counters.collisions, b->counters.collisions) << what;
  EXPECT_EQ(a->counters.wall_hits, b->counters.wall_hits) << what;
  ExpectSaneResult(*a, what);
  return std::move(a).value();
}

}  // namespace weft::stability
