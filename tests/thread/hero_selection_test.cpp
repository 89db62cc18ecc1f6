// Hero selection (tracer.h, "Hero selection"; docs/thread.md): the hero weights' validation, the
// pilot that sets them (favours the bands that return the most energy, skipped for small jobs,
// deterministic) and the bookkeeping with them. Their unbiasedness against uniform heroes is the
// statistical test ThreadEstimators.NonUniformHeroSelectionIsUnbiased (label slow).
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "core/thread/tracer.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::HgBand;

ThreadJob TwoBandJob(uint64_t photons) {
  ThreadJob job;
  job.model.radius_um = 40;
  // Band 0 absorbs strongly (albedo 2/3), band 1 not at all: band 1 returns far more energy.
  job.model.bands = {HgBand(450, 0.1, 0.05, 0.6), HgBand(650, 0.1, 0.0, 0.6)};
  job.grid = BrdfGrid::ThreadGrid(3, 12);
  job.effects.surface = false;
  job.forced_exits = 2;
  job.seed = 5;
  job.photons_per_batch = 1024;
  job.accuracy.photons = photons;
  return job;
}

TEST(HeroSelection, WeightsAreValidated) {
  auto t = ThreadTracer::Create(TwoBandJob(1000).model, VolumeOrder::kMultiple);
  ASSERT_TRUE(t.ok());
  EXPECT_TRUE(t->SetHeroWeights({1.0, 3.0}).ok());
  ASSERT_EQ(t->hero_weights().size(), 2u);
  EXPECT_DOUBLE_EQ(t->hero_weights()[0], 0.25);
  EXPECT_DOUBLE_EQ(t->hero_weights()[1], 0.75);
  for (const std::vector<double>& bad :
       {std::vector<double>{1.0}, std::vector<double>{1.0, 0.0}, std::vector<double>{1.0, NAN},
        std::vector<double>{-1.0, 2.0}}) {
    const Status s = t->SetHeroWeights(bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("hero_weights"), std::string::npos) << s.message();
  }
  EXPECT_TRUE(t->SetHeroWeights({}).ok());
  EXPECT_TRUE(t->hero_weights().empty());

  ThreadJob job = TwoBandJob(1000);
  job.hero_pilot = -1;
  EXPECT_NE(job.Validate().message().find("hero_pilot"), std::string::npos);
  job.hero_pilot = 0;
  job.hero_weights = {1.0, 2.0, 3.0};
  EXPECT_NE(job.Validate().message().find("hero_weights"), std::string::npos);
  job.hero_weights = {1.0, 0.0};
  EXPECT_NE(job.Validate().message().find("hero_weights"), std::string::npos);
}

TEST(HeroSelection, PilotFavoursTheBrighterBandAndIsDeterministic) {
  ThreadJob job = TwoBandJob(40'000);  // pilot: min(2048, 40000 / 16) = 2048 photons
  job.threads = 1;
  auto one = RunThreadJob(job);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_EQ(one->hero_weights.size(), 2u);
  const double sum = one->hero_weights[0] + one->hero_weights[1];
  EXPECT_NEAR(sum, 1.0, 1e-12);
  // pi_k = 0.125 + 0.75 e_k / sum e: the bright band gets most, neither less than the floor.
  EXPECT_GT(one->hero_weights[1], 0.6);
  EXPECT_GE(one->hero_weights[0], 0.125 * (1 - 1e-12));
  EXPECT_EQ(one->photons_launched, 40'000u);  // the pilot's photons are not counted
  job.threads = 2;
  auto two = RunThreadJob(job);
  ASSERT_TRUE(two.ok()) << two.status().ToString();
  EXPECT_EQ(two->hero_weights, one->hero_weights);
  EXPECT_EQ(two->volume, one->volume);
  EXPECT_EQ(two->volume_se, one->volume_se);
}

TEST(HeroSelection, SmallJobsAndOneBandKeepUniformHeroes) {
  auto small = RunThreadJob(TwoBandJob(3000));  // 3000 / 16 < 256: no pilot
  ASSERT_TRUE(small.ok()) << small.status().ToString();
  EXPECT_TRUE(small->hero_weights.empty());
  ThreadJob off = TwoBandJob(40'000);
  off.hero_pilot = 0;
  auto r = RunThreadJob(off);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_TRUE(r->hero_weights.empty());
  ThreadJob one_band = TwoBandJob(40'000);
  one_band.model.bands.resize(1);
  auto r1 = RunThreadJob(one_band);
  ASSERT_TRUE(r1.ok()) << r1.status().ToString();
  EXPECT_TRUE(r1->hero_weights.empty());
}

TEST(HeroSelection, AbsorptionBookkeepingHoldsWithSkewedHeroes) {
  // R + T + A = 1 exactly per inclination (A by difference); the absorption tallied at the
  // collisions (with the 1 / (K pi_k) boost of the rarely picked band) agrees with it.
  ThreadJob job = TwoBandJob(60'000);
  job.hero_weights = {0.1, 0.9};
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (const FractionRow& f : r->fractions) {
    EXPECT_NEAR(f.reflected + f.transmitted + f.absorbed, 1.0, 1e-12);
    const double se = std::hypot(f.absorbed_se, f.absorbed_tallied_se);
    EXPECT_LT(std::abs(f.absorbed - f.absorbed_tallied), 4 * se + 1e-12)
        << f.alpha_lo_deg << " deg, " << f.wavelength_nm << " nm";
  }
}

}  // namespace
}  // namespace weft::thread
