// Effects selection proven by counters (issue 7), determinism across worker counts, input errors.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "core/base/math.h"
#include "tests/thread/thread_test_util.h"

namespace weft::thread {
namespace {

using testing::HgBand;
using testing::OneBandModel;

ThreadJob SmallJob() {
  ThreadJob job;
  job.model.radius_um = 40;
  job.model.bands = {HgBand(450, 0.1, 0.01, 0.6), HgBand(650, 0.05, 0.001, 0.3)};
  job.grid = BrdfGrid::ThreadGrid(3, 8);
  job.accuracy.photons = 20000;
  job.photons_per_batch = 512;
  job.strata = 8;
  job.seed = 5;
  return job;
}

TEST(ThreadEffects, SurfaceOnlyTracesNoPhotons) {
  ThreadJob job = SmallJob();
  job.effects.volume = VolumeEffect::kNone;
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->counters.photons, 0u);
  EXPECT_EQ(r->photons_launched, 0u);
  double vol = 0, surf = 0;
  for (double v : r->volume) vol += v;
  for (double v : r->surface) surf += v;
  EXPECT_EQ(vol, 0.0);
  EXPECT_GT(surf, 0.0);
}

TEST(ThreadEffects, SingleScatteringNeverFollowsPastFirstScattering) {
  ThreadJob job = SmallJob();
  job.effects.volume = VolumeEffect::kSingle;
  auto single = RunThreadJob(job);
  ASSERT_TRUE(single.ok());
  EXPECT_GT(single->counters.collisions, 0u);
  EXPECT_EQ(single->counters.collisions_after_first, 0u) << single->counters.ToString();
  EXPECT_EQ(single->counters.max_order, 1);
  job.effects.volume = VolumeEffect::kMultiple;
  auto multi = RunThreadJob(job);
  ASSERT_TRUE(multi.ok());
  EXPECT_GT(multi->counters.collisions_after_first, 0u);
  EXPECT_GT(multi->counters.max_order, 1);
}

TEST(ThreadEffects, IncidentListFillsOnlyThoseCellsAndTracesFewerInclinations) {
  ThreadJob job = SmallJob();
  job.effects.incident_directions = {DirectionFromAngles(0.2, 0.1), DirectionFromAngles(1.0, 2.0),
                                     DirectionFromAngles(2.0, 4.0)};
  auto r = RunThreadJob(job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  const size_t n_out = job.grid.outgoing_bins(), K = 2;
  int selected = 0;
  for (size_t ib = 0; ib < job.grid.incident_bins(); ++ib) {
    double sum = 0;
    for (size_t c = ib * n_out * K; c < (ib + 1) * n_out * K; ++c) sum += r->volume[c];
    if (r->incident_selected[ib]) {
      ++selected;
      EXPECT_GT(sum, 0.0) << ib;
    } else {
      EXPECT_EQ(sum, 0.0) << ib;
    }
  }
  EXPECT_EQ(selected, 3);
}

TEST(ThreadDeterminism, OneAndTwoThreadsBitIdentical) {
  for (int variant = 0; variant < 3; ++variant) {
    const Estimator e = variant == 1 ? Estimator::kVsf : Estimator::kBeam;
    ThreadJob job = SmallJob();
    job.estimator = e;
    job.forced_exits = variant == 2 ? 2 : 0;
    job.accuracy.photons = e == Estimator::kBeam ? 20000 : 24 * 512 * 2;
    job.threads = 1;
    auto a = RunThreadJob(job);
    job.threads = 2;
    auto b = RunThreadJob(job);
    ASSERT_TRUE(a.ok() && b.ok()) << a.status().ToString() << b.status().ToString();
    ASSERT_EQ(a->volume.size(), b->volume.size());
    EXPECT_EQ(0, std::memcmp(a->volume.data(), b->volume.data(), a->volume.size() * sizeof(double)))
        << EstimatorName(e);
    EXPECT_EQ(0, std::memcmp(a->volume_se.data(), b->volume_se.data(), a->volume.size() * sizeof(double)));
    for (size_t i = 0; i < a->fractions.size(); ++i) {
      EXPECT_EQ(a->fractions[i].reflected, b->fractions[i].reflected);
      EXPECT_EQ(a->fractions[i].absorbed_tallied, b->fractions[i].absorbed_tallied);
    }
    EXPECT_EQ(a->counters.collisions, b->counters.collisions);
  }
}

TEST(ThreadJobValidation, ErrorsNameTheField) {
  ThreadJob job = SmallJob();
  job.model.radius_um = -1;
  auto r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("thread.radius_um"), std::string::npos) << r.status().ToString();
  job = SmallJob();
  job.model.bands[0].phase = nullptr;
  r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("bands[0].phase"), std::string::npos);
  job = SmallJob();
  job.accuracy.photons = 0;
  r = RunThreadJob(job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("accuracy.photons"), std::string::npos);
}

TEST(ThreadSurface, BrdfOfSurfacePartIsReciprocal) {
  // f_beam = f_CT cos theta_i: f_beam(wi, wo) / cos_i is symmetric in (wi, wo) on a grid whose
  // incident and outgoing cells coincide over the upper hemisphere.
  BrdfGrid g{BrdfAxis::UniformTheta(0, kPi, 8), BrdfAxis::UniformPhi(8),
             BrdfAxis::UniformTheta(0, 0.5 * kPi, 4), BrdfAxis::UniformPhi(8)};
  ThreadSurface s;
  s.roughness = 0.4;
  // Use s = 1 (cell centres) so the symmetry is exact up to round-off.
  const auto t = SurfaceTable(g, s, 1);
  const size_t n_out = g.outgoing_bins();
  for (size_t ti = 0; ti < 4; ++ti)
    for (size_t pi = 0; pi < 8; ++pi)
      for (size_t to = 0; to < 4; ++to)
        for (size_t po = 0; po < 8; ++po) {
          const double ci = std::cos(g.theta_in.centre(ti)), co = std::cos(g.theta_out.centre(to));
          const double f1 = t[(ti * 8 + pi) * n_out + to * 8 + po] / ci;
          const double f2 = t[(to * 8 + po) * n_out + ti * 8 + pi] / co;
          EXPECT_NEAR(f1, f2, 1e-12 * (1 + f1));
        }
}

}  // namespace
}  // namespace weft::thread
