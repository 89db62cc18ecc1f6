// Statistical agreement tests (label slow): the source's VSF estimator against the collimated-beam
// estimator, and the shared-path spectral MIS against independent per-band runs.
//
// For two unbiased estimates of the same cells, z = (a - b) / sqrt(se_a^2 + se_b^2) has mean
// square ~1 (the VSF loop's error adds cells in quadrature, an upper bound: mean z^2 <= 1 is
// expected). A bias shows up as mean z^2 >> 1. We require mean z^2 < 1 + 5 sqrt(2 / n) (5 sigma of
// the chi-square mean for n cells) and |z| > 3 in at most 1 % of the cells (0.27 % expected).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::Compare;
using testing::ExpectFractionsAgree;
using testing::HgBand;

void ExpectAgreement(const testing::ZSummary& z, const std::string& what) {
  ASSERT_GT(z.n, 100) << what;
  EXPECT_LT(z.mean_z2, 1 + 5 * std::sqrt(2.0 / z.n)) << what << ": " << z.ToString();
  EXPECT_LE(z.over3, std::max(3, z.n / 100)) << what << ": " << z.ToString();
}

TEST(ThreadEstimators, VsfAndBeamAgreeWithinMonteCarloError) {
  ThreadJob job;
  job.model.radius_um = 50;
  job.model.bands = {HgBand(550, 0.06, 0.004, 0.5)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);  // 30-degree output cells
  job.effects.surface = false;
  job.seed = 21;
  job.threads = 2;
  job.photons_per_batch = 2048;
  job.accuracy.photons = 1'000'000;
  auto beam = RunThreadJob(job);
  ASSERT_TRUE(beam.ok()) << beam.status().ToString();

  job.estimator = Estimator::kVsf;
  job.vsf_theta_bins = 9;   // 10-degree incident cells over A's hemisphere
  job.vsf_phi_bins = 24;
  job.vsf_psi_bins = 72;    // 5-degree steps of the loop around the circumference
  job.loop_subsamples = 6;  // 36 directions per output incident cell in the loop
  job.photons_per_batch = 4096;
  job.accuracy.photons = 216ull * 4096;
  auto vsf = RunThreadJob(job);
  ASSERT_TRUE(vsf.ok()) << vsf.status().ToString();

  const auto z = Compare(vsf->volume, vsf->volume_se, beam->volume, beam->volume_se, 0.2);
  ExpectAgreement(z, "VSF vs beam");
  // Integrated over the outgoing hemisphere (per incident cell), where the errors are small.
  double worst = 0;
  const size_t n_out = job.grid.outgoing_bins();
  for (size_t ib = 0; ib < job.grid.incident_bins(); ++ib) {
    double a = 0, b = 0, va = 0, vb = 0;
    for (size_t to = 0; to < job.grid.theta_out.bins(); ++to)
      for (size_t po = 0; po < job.grid.phi_out.bins(); ++po) {
        const size_t i = ib * n_out + to * job.grid.phi_out.bins() + po;
        const double t0 = job.grid.theta_out.edges()[to], t1 = job.grid.theta_out.edges()[to + 1];
        const double w = 0.5 * (Sqr(std::sin(t1)) - Sqr(std::sin(t0))) * kTwoPi / 12;
        a += w * vsf->volume[i];
        b += w * beam->volume[i];
        va += Sqr(w * vsf->volume_se[i]);
        vb += Sqr(w * beam->volume_se[i]);
      }
    worst = std::max(worst, std::abs(a - b) / std::sqrt(va + vb));
    if (std::getenv("WEFT_DEBUG")) std::printf("cell %zu: vsf %.5f beam %.5f z %.2f\n", ib, a, b, (a - b) / std::sqrt(va + vb));
  }
  EXPECT_LT(worst, 4.0) << "hemispherical integrals per incident cell";
  // R, T, A per inclination and band: the VSF's (flux-weighted over A's hemisphere) against the
  // beam's, two independent estimates of the same fractions.
  ASSERT_EQ(vsf->fractions.size(), beam->fractions.size());
  for (size_t i = 0; i < beam->fractions.size(); ++i) {
    const FractionRow &a = vsf->fractions[i], &b = beam->fractions[i];
    ASSERT_GT(a.photons, 1000u);
    EXPECT_LT(std::abs(a.reflected - b.reflected), 4 * std::hypot(a.reflected_se, b.reflected_se)) << a.alpha_lo_deg;
    EXPECT_LT(std::abs(a.transmitted - b.transmitted), 4 * std::hypot(a.transmitted_se, b.transmitted_se))
        << a.alpha_lo_deg;
    EXPECT_LT(std::abs(a.absorbed - b.absorbed), 4 * std::hypot(a.absorbed_se, b.absorbed_se)) << a.alpha_lo_deg;
  }
}

// Three bands with different sigma_t, albedo and phase function, 30-degree cells.
ThreadJob ThreeBandJob() {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.12, 0.03, 0.8), HgBand(550, 0.06, 0.01, 0.5),
                     HgBand(650, 0.02, 0.001, 0.1)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  return job;
}

TEST(ThreadEstimators, SharedSpectralPathsAreUnbiased) {
  ThreadJob job = ThreeBandJob();
  job.effects.surface = false;
  job.seed = 33;
  job.threads = 2;
  job.accuracy.photons = 1'000'000;
  auto shared = RunThreadJob(job);
  ASSERT_TRUE(shared.ok()) << shared.status().ToString();
  job.spectral = SpectralMode::kIndependent;
  auto indep = RunThreadJob(job);
  ASSERT_TRUE(indep.ok()) << indep.status().ToString();
  EXPECT_EQ(indep->photons_launched, 3 * shared->photons_launched);

  ExpectAgreement(Compare(shared->volume, shared->volume_se, indep->volume, indep->volume_se, 0.2),
                  "shared vs independent table");
  ASSERT_EQ(shared->hero_weights.size(), 3u);  // the pilot's (1M photons: 2048 in the pilot)
  ExpectFractionsAgree(*shared, *indep);
}

TEST(ThreadEstimators, ForcedExitsAreUnbiased) {
  // Next-event estimation towards the wall (tracer.h) against the plain walk, same medium, shared
  // spectral paths over two bands.
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.12, 0.02, 0.8), HgBand(650, 0.04, 0.002, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.seed = 55;
  job.threads = 2;
  job.accuracy.photons = 800'000;
  auto plain = RunThreadJob(job);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  job.forced_exits = 2;
  job.seed = 56;
  job.accuracy.photons = 200'000;
  auto forced = RunThreadJob(job);
  ASSERT_TRUE(forced.ok()) << forced.status().ToString();
  ExpectAgreement(Compare(forced->volume, forced->volume_se, plain->volume, plain->volume_se, 0.2),
                  "forced exits vs plain walk");
  for (size_t i = 0; i < plain->fractions.size(); ++i) {
    const FractionRow &a = forced->fractions[i], &b = plain->fractions[i];
    EXPECT_LT(std::abs(a.reflected - b.reflected), 4 * std::hypot(a.reflected_se, b.reflected_se))
        << a.alpha_lo_deg << " " << a.wavelength_nm;
    EXPECT_LT(std::abs(a.transmitted - b.transmitted), 4 * std::hypot(a.transmitted_se, b.transmitted_se))
        << a.alpha_lo_deg << " " << a.wavelength_nm;
  }
  std::printf("plain: %.1f s error %.4f; forced: %.1f s error %.4f\n", plain->seconds, plain->volume_error,
              forced->seconds, forced->volume_error);
}

ThreadJob SmallForcedJob(uint64_t seed, uint64_t photons) {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.12, 0.02, 0.8), HgBand(650, 0.04, 0.002, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.seed = seed;
  job.threads = 2;
  job.forced_exits = 2;
  job.accuracy.photons = photons;
  return job;
}

TEST(ThreadEstimators, TallyRouletteIsUnbiased) {
  // Roulette on the table's records (job.tally_roulette) against none: independent seeds, every
  // cell within Monte Carlo error. A high threshold (0.05, five times the default) makes most
  // records go through the roulette.
  ThreadJob job = SmallForcedJob(61, 120'000);
  job.tally_roulette = 0;
  auto off = RunThreadJob(job);
  ASSERT_TRUE(off.ok()) << off.status().ToString();
  job.tally_roulette = 0.05;
  job.seed = 62;
  auto on = RunThreadJob(job);
  ASSERT_TRUE(on.ok()) << on.status().ToString();
  ExpectAgreement(Compare(on->volume, on->volume_se, off->volume, off->volume_se, 0.2), "tally roulette vs none");
  std::printf("roulette off: %.1f s error %.4f; 0.05: %.1f s error %.4f\n", off->seconds, off->volume_error,
              on->seconds, on->volume_error);
}

TEST(ThreadEstimators, NonUniformHeroSelectionIsUnbiased) {
  // Hero band picked with probabilities pi (ThreadTracer::SetHeroWeights; the MIS denominator
  // sum_k pi_k p_k) against uniform heroes, independent seeds: three bands with different
  // sigma_t, albedo and phase function, forced exits and the roulettes on, the absorbing band
  // chosen rarely (pi 0.05), so its weights carry the 1 / (K pi) boost.
  ThreadJob job = ThreeBandJob();
  job.effects.surface = false;
  job.threads = 2;
  job.forced_exits = 4;
  job.seed = 81;
  job.accuracy.photons = 300'000;
  job.hero_pilot = 0;  // uniform
  auto uniform = RunThreadJob(job);
  ASSERT_TRUE(uniform.ok()) << uniform.status().ToString();
  EXPECT_TRUE(uniform->hero_weights.empty());
  job.seed = 82;
  job.hero_weights = {0.05, 0.25, 0.7};
  auto skewed = RunThreadJob(job);
  ASSERT_TRUE(skewed.ok()) << skewed.status().ToString();
  ASSERT_EQ(skewed->hero_weights.size(), 3u);
  ExpectAgreement(Compare(skewed->volume, skewed->volume_se, uniform->volume, uniform->volume_se, 0.2),
                  "hero weights vs uniform heroes");
  ExpectFractionsAgree(*skewed, *uniform);
}

TEST(ThreadEstimators, FoldedSymmetriesAgreeWithUnfoldedTallies) {
  // The cylinder's mirror symmetries (y -> -y, x -> -x of B's frame): each cell estimated from its
  // own exits only (unfolded) against the orbit-averaged table (folded), independent seeds.
  ThreadJob job = SmallForcedJob(71, 150'000);
  job.fold_symmetries = false;
  auto unfolded = RunThreadJob(job);
  ASSERT_TRUE(unfolded.ok()) << unfolded.status().ToString();
  job.fold_symmetries = true;
  job.seed = 72;
  auto folded = RunThreadJob(job);
  ASSERT_TRUE(folded.ok()) << folded.status().ToString();
  ExpectAgreement(Compare(folded->volume, folded->volume_se, unfolded->volume, unfolded->volume_se, 0.2),
                  "folded vs unfolded");
  // Folding pools four cells: the error falls by ~2 at equal photons.
  EXPECT_LT(folded->volume_error, 0.7 * unfolded->volume_error);
}

}  // namespace
}  // namespace weft::thread
