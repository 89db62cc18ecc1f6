// The beam estimator's importance sampling of the inclination and the impact parameter
// (ThreadJob::beam_importance, docs/thread.md "Estimator (b)") against the plain sampling
// (p(alpha) ~ sin^2 alpha, b uniform): the same table cell by cell and the same R, T, A within
// Monte Carlo error, independent seeds. Plain walk (no forced exits): one exit per photon, so the
// cells' errors are (nearly) independent and the chi-square criteria of estimators_test.cpp hold.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::Compare;
using testing::HgBand;

ThreadJob PolarJob(bool importance, uint64_t seed, uint64_t photons) {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.12, 0.02, 0.8), HgBand(650, 0.04, 0.002, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);  // 30-degree cells: the polar rows are theta_in < 30 and > 150
  job.effects.surface = false;
  job.seed = seed;
  job.threads = 2;
  job.accuracy.photons = photons;
  job.beam_importance = importance;
  return job;
}

TEST(ThreadBeamSampling, ImportanceSamplingAgreesWithPlainSampling) {
  auto plain = RunThreadJob(PolarJob(false, 61, 600'000));
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  auto is = RunThreadJob(PolarJob(true, 62, 600'000));
  ASSERT_TRUE(is.ok()) << is.status().ToString();
  const auto z = Compare(is->volume, is->volume_se, plain->volume, plain->volume_se, 0.2);
  std::printf("importance vs plain: %s\n", z.ToString().c_str());
  ASSERT_GT(z.n, 100);
  EXPECT_LT(z.mean_z2, 1 + 5 * std::sqrt(2.0 / z.n)) << z.ToString();
  EXPECT_LE(z.over3, std::max(3, z.n / 100)) << z.ToString();
  testing::ExpectFractionsAgree(*is, *plain);
  for (size_t i = 0; i < plain->fractions.size(); ++i) {
    const FractionRow &a = is->fractions[i], &b = plain->fractions[i];
    EXPECT_NEAR(a.reflected + a.transmitted + a.absorbed, 1.0, 1e-12);
    EXPECT_LT(std::abs(a.reflected_specular - b.reflected_specular), 0.01) << a.alpha_lo_deg;
  }
  // The cross-section (reciprocity quantity) too, where its errors are small.
  const auto zc = Compare(is->cross_section, is->cross_section_se, plain->cross_section, plain->cross_section_se, 0.2);
  ASSERT_GT(zc.n, 20);
  EXPECT_LT(zc.mean_z2, 1 + 5 * std::sqrt(2.0 / zc.n)) << zc.ToString();
  // What it is for: the polar rows (theta_in < 30 deg and > 150 deg) get more samples, so their
  // error at equal photons is lower (errors of the rows' hemispherical sums).
  auto row_rel_error = [&](const ThreadResult& r, size_t ti) {
    double s = 0, v = 0;
    for (size_t pi = 0; pi < r.grid.phi_in.bins(); ++pi)
      for (size_t to = 0; to < r.grid.theta_out.bins(); ++to)
        for (size_t po = 0; po < r.grid.phi_out.bins(); ++po)
          for (size_t k = 0; k < r.bands(); ++k) {
            const size_t i = r.Index(ti, pi, to, po, k);
            s += r.volume[i];
            v += r.volume_se[i] * r.volume_se[i];
          }
    return std::sqrt(v) / s;
  };
  const size_t last = plain->grid.theta_in.bins() - 1;
  std::printf("polar rows' relative error, plain vs importance: %.4f %.4f / %.4f %.4f; volume error %.4f %.4f\n",
              row_rel_error(*plain, 0), row_rel_error(*is, 0), row_rel_error(*plain, last), row_rel_error(*is, last),
              plain->volume_error, is->volume_error);
  EXPECT_LT(row_rel_error(*is, 0), row_rel_error(*plain, 0));
  EXPECT_LT(row_rel_error(*is, last), row_rel_error(*plain, last));
}

// WEFT_SEED_SWEEP=n: the same criteria for n more pairs of seeds, printing the statistic (its spread
// over seeds; ~4 s per pair, so not run by default). n = 6 gave mean z^2 0.92-1.03, |z| > 3 in 0-20
// of 5184 cells (four cells per orbit share one value).
TEST(ThreadBeamSampling, SeedSweep) {
  const char* e = std::getenv("WEFT_SEED_SWEEP");
  if (!e) GTEST_SKIP() << "set WEFT_SEED_SWEEP=n to run";
  for (int i = 0; i < std::atoi(e); ++i) {
    auto plain = RunThreadJob(PolarJob(false, 1001 + 2 * i, 600'000));
    auto is = RunThreadJob(PolarJob(true, 1002 + 2 * i, 600'000));
    ASSERT_TRUE(plain.ok() && is.ok());
    const auto z = Compare(is->volume, is->volume_se, plain->volume, plain->volume_se, 0.2);
    std::printf("seeds %d/%d: %s\n", 1001 + 2 * i, 1002 + 2 * i, z.ToString().c_str());
    EXPECT_LT(z.mean_z2, 1 + 5 * std::sqrt(2.0 / z.n)) << z.ToString();
    EXPECT_LE(z.over3, std::max(3, z.n / 100)) << z.ToString();
  }
}

}  // namespace
}  // namespace weft::thread
