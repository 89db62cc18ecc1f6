// The tracer's forced-exit roulette (ThreadTracer::Trace's forced_roulette, tracer.h): a chain of
// upper bounds of a record's largest band weight (B0 for a whole collision before any direction is
// drawn, B1 per record before its table rows, B2 the record bound), each rouletted on the limit so
// far, the survivors scaled by tau / limit. Tested here: the bounds are true bounds (the phase
// ratio bounds of SpectralPhaseTable, ForcedRatioBound, ThreadWall::MinDistanceToWall, whose
// composition makes B0 >= B1 >= B2); unbiased: the exit tallies of a run with the roulette agree
// with a run without it, bin by bin and band by band within Monte Carlo error (independent seeds),
// while most records and many collisions' forced exits are dropped; R + T + A with the roulette
// against the absorption tallied at collisions; and the whole engine stays deterministic: a
// cotton-like 33-band job gives the same bits on 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/medium/phase.h"
#include "core/optics/fresnel.h"
#include "core/thread/band_math.h"
#include "core/thread/spectral_phase.h"
#include "core/thread/thread_job.h"
#include "core/thread/tracer.h"
#include "tests/thread/thread_test_util.h"
#include "tests/thread/traced_bins.h"

namespace weft::thread {
namespace {

using testing::HgBand;
using testing::TraceBinned;
using testing::TwoSidedZ;
using testing::Binned;

TEST(ForcedExitRoulette, AgreesWithNoRouletteBinByBin) {
  ThreadModel m;
  m.radius_um = 40;
  // Different sigma_t, albedos and phase functions, so every part of the bound is exercised.
  m.bands = {HgBand(450, 0.15, 0.03, 0.85), HgBand(550, 0.10, 0.01, 0.6), HgBand(650, 0.05, 0.001, 0.3)};
  auto tr = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  const int photons = 100000, forced = 4;
  const Binned off = TraceBinned(*tr, 5, photons, forced, 0.0);
  const Binned on = TraceBinned(*tr, 6, photons, forced, 0.05);
  // The roulette is active: most records dropped (at 0.05 far more than the 80 % of the cotton case).
  EXPECT_LT(on.records_per_photon, 0.5 * off.records_per_photon)
      << on.records_per_photon << " vs " << off.records_per_photon;
  // Most collisions far from the wall: their forced exits are rouletted at once (bound B0).
  EXPECT_GT(on.counters.forced_skipped, on.counters.collisions / 10) << on.counters.ToString();
  EXPECT_EQ(off.counters.forced_skipped, 0u);
  // The honest statistic. A photon's forced exits land in many bins, so the bins' z values are
  // correlated (the spread of their mean z^2 is several times that of independent bins; see
  // runner_test's note): no test on the sum of the bins' z^2. Instead (1) every bin's z, each
  // exactly standard normal in the limit whatever the correlation (per-photon totals per bin,
  // independent runs), against the Bonferroni bound for the family (valid under any dependence),
  // and (2) the per-band totals of all exits (one independent per-photon quantity per band), at
  // 3.5 sigma, with enough photons that a 10 % bias would be > 4 of their sigma.
  const testing::ZSummary z = testing::Compare(on.mean, on.se, off.mean, off.se, 0.2);
  ASSERT_GT(z.n, 60) << z.ToString();
  EXPECT_LT(z.max_abs_z, TwoSidedZ(1e-3 / z.n)) << z.ToString();
  for (size_t k = 0; k < tr->bands(); ++k) {
    const double s = std::hypot(on.total_se[k], off.total_se[k]);
    EXPECT_LT(s, 0.025 * off.total_mean[k]) << k;
    EXPECT_LT(std::abs(on.total_mean[k] - off.total_mean[k]), 3.5 * s)
        << "band " << k << ": " << on.total_mean[k] << " vs " << off.total_mean[k] << " +- " << s;
  }
  std::printf("forced-exit roulette 0.05 vs none: %s (Bonferroni bound %.2f); records/photon %.1f vs %.1f; "
              "collisions with all forced exits skipped %.1f %%\n",
              z.ToString().c_str(), TwoSidedZ(1e-3 / z.n), on.records_per_photon, off.records_per_photon,
              100.0 * static_cast<double>(on.counters.forced_skipped) / static_cast<double>(on.counters.collisions));
}

TEST(ForcedExitRoulette, SurvivorsCarryTauWhenEveryRecordIsRouletted) {
  // With tau above every bound (here B2 <= max_k a_k K / M < 1 = tau), every forced record goes
  // through the whole chain B0 >= B1 >= B2 and a survivor is scaled by tau / B2, the record bound
  // of its own weights: with one band (B2 = the weight itself) every forced survivor weighs
  // exactly tau, with several its largest band weight is at most tau. A stage whose bound were
  // below B2 (B0 or B1 not a bound) would leave the limit there and scale its survivors above
  // tau. The walk's own exits: with one band they weigh at most the entry weight (< tau); with
  // three bands (MIS weights up to K times a) the host index is 1, so that the walk's only exits
  // are the unscattered ones (order 0: no internal reflections), and the forced ones are told
  // apart by their order.
  ThreadModel one;
  one.radius_um = 40;
  one.bands = {HgBand(550, 0.1, 0.01, 0.8)};
  ThreadModel three;
  three.radius_um = 40;
  three.n_host = 1.0;
  three.bands = {HgBand(450, 0.15, 0.03, 0.85), HgBand(550, 0.10, 0.01, 0.6), HgBand(650, 0.05, 0.001, -0.3)};
  for (const ThreadModel* m : {&one, &three}) {
    auto tr = ThreadTracer::Create(*m, VolumeOrder::kMultiple);
    ASSERT_TRUE(tr.ok());
    const double tau = 1;
    const size_t K = tr->bands();
    std::vector<double> scratch(6 * K), absorbed(K);
    TraceCounters counters;
    Rng rng(8, 0, 0);
    double max_weight = 0;
    int at_tau = 0, records = 0;
    for (int p = 0; p < 3000; ++p) {
      tr->Trace(40, 0, Vec3(-1, 0, 0), 0.95, rng, scratch.data(), absorbed.data(), &counters,
                [&](double, const Vec3&, const double* w, int order) {
                  if (K > 1 && order == 0) return;
                  double wmax = 0;
                  for (size_t k = 0; k < K; ++k) wmax = std::max(wmax, w[k]);
                  max_weight = std::max(max_weight, wmax);
                  at_tau += std::abs(wmax - tau) <= 1e-9 * tau;
                  ++records;
                },
                4, tau);
    }
    EXPECT_GT(counters.forced_skipped, 0u) << counters.ToString();
    EXPECT_LE(max_weight, tau * (1 + 1e-9)) << K;
    EXPECT_GT(records, 300);
    if (K == 1) {
      EXPECT_GT(at_tau, records / 2) << at_tau << " of " << records;
    }
  }
}

TEST(ForcedExitRoulette, PhaseRatioBoundsHoldAtEveryDirectionAndAreAttained) {
  // RatioMin(h)[k] bounds p_k / p_h from below over all mu: at the nodes (where it is attained)
  // and between them (the interpolants' ratio is monotone on each interval), for peaked,
  // backward and isotropic (null) bands.
  std::vector<std::shared_ptr<const PhaseFunction>> phases = {
      std::make_shared<HenyeyGreensteinPhase>(0.95), std::make_shared<HenyeyGreensteinPhase>(0.5),
      std::make_shared<HenyeyGreensteinPhase>(-0.2), nullptr};
  auto t = SpectralPhaseTable::Build(phases, 256);
  ASSERT_TRUE(t.ok());
  const size_t K = phases.size();
  Rng rng(3, 0, 0);
  std::vector<double> v(K), seen(K * K, HUGE_VAL);
  for (int i = 0; i < 200000; ++i) {
    const double mu = i < 1000 ? -1.0 + 2.0 * i / 999.0 : 2 * rng.Uniform() - 1;
    t->EvalAll(mu, v.data());
    for (size_t h = 0; h < K; ++h) {
      for (size_t k = 0; k < K; ++k) {
        const double q = v[k] / v[h];
        ASSERT_GE(q, t->RatioMin(h)[k] * (1 - 1e-12)) << h << " " << k << " " << mu;
        seen[h * K + k] = std::min(seen[h * K + k], q);
      }
    }
  }
  for (size_t h = 0; h < K; ++h) {
    EXPECT_EQ(t->RatioMin(h)[h], 1.0);
    for (size_t k = 0; k < K; ++k) {  // attained at mu = +-1, which the scan includes
      EXPECT_NEAR(seen[h * K + k] / t->RatioMin(h)[k], 1.0, 1e-9) << h << " " << k;
    }
  }
}

TEST(ForcedExitRoulette, ForcedRatioBoundHoldsForEveryDirection) {
  // max_i(a_i r_i p_i) / sum_j r_j p_j <= ForcedRatioBound(r, a, grp, gs) for every direction,
  // lo_ij the least ratios p_j / p_i over the directions (random densities at 64 directions, some
  // bands zero at some), grp their least per group of gs bands j; the bound is at least the one
  // with every lo_ij (equal for groups of one), and attained when every ratio is 1.
  Rng rng(4, 0, 0);
  for (int trial = 0; trial < 3000; ++trial) {
    const size_t K = 1 + rng.UniformInt(40), D = 64;
    std::vector<double> r(K), a(K), p(D * K), lo(K * K, HUGE_VAL);
    for (size_t k = 0; k < K; ++k) {
      r[k] = std::exp(8 * rng.Uniform() - 4);
      a[k] = rng.Uniform();
    }
    for (size_t s = 0; s < D; ++s) {
      for (size_t k = 0; k < K; ++k) p[s * K + k] = rng.Uniform() < 0.02 ? 0.0 : std::exp(3 * rng.Uniform());
    }
    for (size_t s = 0; s < D; ++s)
      for (size_t i = 0; i < K; ++i)
        if (p[s * K + i] > 0)
          for (size_t j = 0; j < K; ++j) lo[i * K + j] = std::min(lo[i * K + j], p[s * K + j] / p[s * K + i]);
    for (size_t i = 0; i < K; ++i) {
      for (size_t j = 0; j < K; ++j) {
        if (std::isinf(lo[i * K + j])) lo[i * K + j] = 0;
      }
      lo[i * K + i] = 1;
    }
    const size_t gs = 1 + trial % 6, ng = (K + gs - 1) / gs;
    std::vector<double> grp(ng * K, HUGE_VAL);
    for (size_t i = 0; i < K; ++i)
      for (size_t j = 0; j < K; ++j) grp[(j / gs) * K + i] = std::min(grp[(j / gs) * K + i], lo[i * K + j]);
    std::vector<double> own(K);
    for (size_t i = 0; i < K; ++i) own[i] = grp[(i / gs) * K + i];
    const double bound = ForcedRatioBound(r.data(), a.data(), grp.data(), own.data(), gs, K);
    double full = 0;  // with every lo_ij (the grouped bound is looser)
    for (size_t i = 0; i < K; ++i) {
      double den = 0;
      for (size_t j = 0; j < K; ++j) den += r[j] * lo[i * K + j];
      full = std::max(full, a[i] * r[i] / den);
    }
    ASSERT_GE(bound, full * (1 - 1e-12)) << trial;
    if (gs == 1) {
      ASSERT_NEAR(bound / full, 1.0, 1e-12) << trial;
    }
    for (size_t s = 0; s < D; ++s) {
      double mx = 0, sum = 0;
      for (size_t k = 0; k < K; ++k) {
        mx = std::max(mx, a[k] * r[k] * p[s * K + k]);
        sum += r[k] * p[s * K + k];
      }
      if (sum > 0) {
        ASSERT_LE(mx / sum, bound * (1 + 1e-12)) << trial << " " << s;
      }
    }
  }
  // Attained: identical densities (every ratio 1) give max a_i r_i / sum r.
  const double r[3] = {1, 2, 3}, a[3] = {0.9, 0.5, 0.4}, ones[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  EXPECT_DOUBLE_EQ(ForcedRatioBound(r, a, ones, ones, 2, 3), 1.2 / 6);
}

TEST(ForcedExitRoulette, MinDistanceToWallIsBelowEveryWallDistance) {
  // ThreadWall::MinDistanceToWall(q) <= Exit(q, d).t for every direction (points anywhere inside,
  // also within rounding of the wall), and close to it along the outward radius.
  const double R = 100;
  const ThreadWall wall(R, 1.557);
  Rng rng(5, 0, 0);
  for (int i = 0; i < 200000; ++i) {
    const double rad = R * (i % 4 == 0 ? 1 - std::exp(-30 * rng.Uniform()) : std::sqrt(rng.Uniform()));
    const double ang = kTwoPi * rng.Uniform();
    const Vec3 q(rad * std::cos(ang), rad * std::sin(ang), 0);
    const double z = 2 * rng.Uniform() - 1, ph = kTwoPi * rng.Uniform(), sz = std::sqrt(1 - z * z);
    const Vec3 d(sz * std::cos(ph), sz * std::sin(ph), z);
    const double dmin = wall.MinDistanceToWall(q);
    ASSERT_GE(dmin, 0.0);
    ASSERT_LE(dmin, wall.Exit(q, d).t) << rad << " " << z;
    ASSERT_LE(dmin, wall.Exit(q, Normalize(Vec3(q.x, q.y, 0))).t);
    if (rad < 0.99 * R) {
      ASSERT_NEAR(dmin, wall.Exit(q, Normalize(Vec3(q.x, q.y, 0))).t, 1e-9 * R);
    }
  }
}

TEST(ForcedExitRoulette, AbsorptionBookkeepingAgreesWithTheTallyWithTheRoulette) {
  // With forced exits and a coarse roulette, R + T + A = 1 by bookkeeping (A = 1 - R - T), and
  // that A agrees with the absorption tallied at collisions (an independent estimate) within 4
  // sigma per row: the survivors' scaled weights keep R and T unbiased.
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.12, 0.03, 0.85), HgBand(650, 0.06, 0.004, 0.4)};
  job.grid = BrdfGrid::ThreadGrid(3, 6);
  job.effects.surface = false;
  job.forced_exits = 8;
  job.tally_roulette = 0.05;
  job.accuracy.photons = 40000;
  job.seed = 11;
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GT(r->counters.forced_skipped, 0u) << r->counters.ToString();
  for (const FractionRow& f : r->fractions) {
    EXPECT_NEAR(f.reflected + f.transmitted + f.absorbed, 1.0, 1e-12);
    const double s = std::hypot(f.absorbed_se, f.absorbed_tallied_se);
    ASSERT_GT(s, 0.0);
    EXPECT_LT(std::abs(f.absorbed - f.absorbed_tallied), 4 * s) << f.alpha_lo_deg << " " << f.wavelength_nm;
    std::printf("  alpha %.0f-%.0f, %.0f nm: A %.5f (1 - R - T) vs %.5f (tallied), z = %.2f\n", f.alpha_lo_deg,
                f.alpha_hi_deg, f.wavelength_nm, f.absorbed, f.absorbed_tallied, (f.absorbed - f.absorbed_tallied) / s);
  }
}

TEST(ForcedExitRoulette, ZeroThresholdIsTheOldPath) {
  // tau = 0 (the default) draws no extra random numbers and drops nothing: the same records, bit
  // for bit, as a call without the argument.
  ThreadModel m;
  m.radius_um = 30;
  m.bands = {HgBand(450, 0.15, 0.03, 0.85), HgBand(650, 0.05, 0.001, 0.3)};
  auto tr = ThreadTracer::Create(m, VolumeOrder::kMultiple);
  ASSERT_TRUE(tr.ok());
  std::vector<double> a, b, scratch(12), absorbed(2);
  TraceCounters c;
  for (int pass = 0; pass < 2; ++pass) {
    Rng rng(9, 1, 2);
    std::vector<double>& out = pass == 0 ? a : b;
    for (int p = 0; p < 300; ++p) {
      auto cb = [&](double psi, const Vec3&, const double* w, int) {
        out.push_back(psi);
        out.push_back(w[0]);
        out.push_back(w[1]);
      };
      if (pass == 0) {
        tr->Trace(30, 0, Vec3(-1, 0, 0), 0.9, rng, scratch.data(), absorbed.data(), &c, cb, 3);
      } else {
        tr->Trace(30, 0, Vec3(-1, 0, 0), 0.9, rng, scratch.data(), absorbed.data(), &c, cb, 3, 0.0);
      }
    }
  }
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
}

TEST(ForcedExitRoulette, CottonLikeJobBitIdenticalOnOneAndTwoThreads) {
  // 33 bands like the cotton example (R = 100 um, sigma_s 0.08-0.13, dye absorption up to 0.05),
  // 8 forced exits, the default tally roulette: the kernels' sums and exps, the phase-table reuse
  // and the roulette's draws must not depend on the worker count.
  ThreadJob job;
  job.model.radius_um = 100;
  for (int k = 0; k < 33; ++k) {
    const double wl = 380 + 10 * k;
    const double sa = 0.0015 + 0.05 * std::exp(-Sqr((wl - 525) / 40));
    job.model.bands.push_back(HgBand(wl, 0.13 - 0.05 * k / 32.0, sa, 0.79 + 0.05 * k / 32.0));
  }
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.forced_exits = 8;
  job.accuracy.photons = 3000;
  job.photons_per_batch = 256;
  job.seed = 21;
  job.threads = 1;
  auto a = RunThreadJob(job);
  job.threads = 2;
  auto b = RunThreadJob(job);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status().ToString() << b.status().ToString();
  ASSERT_EQ(a->volume.size(), b->volume.size());
  EXPECT_EQ(0, std::memcmp(a->volume.data(), b->volume.data(), a->volume.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(a->volume_se.data(), b->volume_se.data(), a->volume.size() * sizeof(double)));
  ASSERT_EQ(a->fractions.size(), b->fractions.size());
  for (size_t i = 0; i < a->fractions.size(); ++i) {
    EXPECT_EQ(a->fractions[i].reflected, b->fractions[i].reflected);
    EXPECT_EQ(a->fractions[i].transmitted, b->fractions[i].transmitted);
    EXPECT_EQ(a->fractions[i].absorbed_tallied, b->fractions[i].absorbed_tallied);
  }
  EXPECT_EQ(a->counters.collisions, b->counters.collisions);
  EXPECT_EQ(a->counters.exits, b->counters.exits);
}

}  // namespace
}  // namespace weft::thread
