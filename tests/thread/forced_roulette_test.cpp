// The tracer's forced-exit roulette (ThreadTracer::Trace's forced_roulette, tracer.h): records whose
// bound on the largest band weight is below the threshold survive with probability bound / tau,
// scaled up by tau / bound, before their per-band work. Unbiased: the exit tallies of a run with
// the roulette agree with a run without it, bin by bin within Monte Carlo error (independent
// seeds), while most records are dropped. And the whole engine with the new kernels stays
// deterministic: a cotton-like 33-band job gives the same bits on 1 and 2 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/base/math.h"
#include "core/base/rng.h"
#include "core/optics/fresnel.h"
#include "core/thread/thread_job.h"
#include "core/thread/tracer.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::HgBand;

// Per-photon tallies of the exits of `photons` photons entering a thread in a perpendicular beam
// (uniform impact parameter), binned by exit position psi (12 bins), |wo.z| (3 bins) and band:
// mean and standard error per bin over photons.
struct Binned {
  std::vector<double> mean, se;
  double records_per_photon = 0;
};

constexpr int kPsiBins = 12, kZBins = 3;

Binned TraceBinned(const ThreadTracer& tr, uint64_t seed, int photons, int forced, double tau) {
  const size_t K = tr.bands(), nb = kPsiBins * kZBins * K;
  std::vector<double> s1(nb), s2(nb), cur(nb), scratch(6 * K), absorbed(K);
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
                 for (size_t k = 0; k < K; ++k) cur[(ip * kZBins + iz) * K + k] += w[k];
               },
               forced, tau);
    }
    for (size_t i = 0; i < nb; ++i) {
      s1[i] += cur[i];
      s2[i] += cur[i] * cur[i];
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
  out.records_per_photon = static_cast<double>(records) / N;
  return out;
}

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
  const testing::ZSummary z = testing::Compare(on.mean, on.se, off.mean, off.se, 0.2);
  ASSERT_GT(z.n, 60) << z.ToString();
  // mean z^2 ~ 1 +- sqrt(2 / n); |z| > 3 in at most ~1 % of the bins (plus one).
  EXPECT_LT(z.mean_z2, 1.0 + 5.0 * std::sqrt(2.0 / z.n)) << z.ToString();
  EXPECT_LE(z.over3, 1 + z.n / 100) << z.ToString();
  std::printf("forced-exit roulette 0.05 vs none: %s; records/photon %.1f vs %.1f\n", z.ToString().c_str(),
              on.records_per_photon, off.records_per_photon);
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
