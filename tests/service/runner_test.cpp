// The thread JobRunner: task tallies round-trip exactly, merging is order-fixed and a one-tally
// merge is the identity, the plan and the cache key (what is in it and what is not), and that the
// merged estimate agrees with a single run of the same total photons within Monte Carlo error.
#include <gtest/gtest.h>

#include <cmath>

#include "proto/convert/thread_convert.h"
#include "server/runner/job_runner.h"
#include "server/runner/thread_tally.h"

namespace weft::server {
namespace {

weft::v1::JobSpec Spec(uint64_t photons, uint64_t seed) {
  auto s = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 60,
      "medium": {"host_index": 1.557,
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 650]},
    "output_grid": {"resolution_deg": 30}})");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  s->mutable_accuracy()->set_photons(photons);
  s->set_seed(seed);
  return *s;
}

std::shared_ptr<const PreparedJob> Prepare(const weft::v1::JobSpec& spec, uint64_t per_task = 4096) {
  RunnerOptions o;
  o.photons_per_task = per_task;
  auto p = MakeThreadJobRunner(o)->Prepare(spec);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? *p : nullptr;
}

TEST(ThreadTally, EncodeDecodeIsExact) {
  auto job = Prepare(Spec(4096, 3));
  auto out = job->RunTask(0, nullptr, nullptr);
  ASSERT_TRUE(out.ok()) << out.status().ToString();
  auto t = DecodeThreadTally(out->tally);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(EncodeThreadTally(*t), out->tally);
  EXPECT_EQ(t->photons, 4096u);
  // Truncation and garbage are DATA_LOSS, not crashes.
  for (size_t cut : {size_t{0}, size_t{3}, size_t{20}, out->tally.size() / 2, out->tally.size() - 1}) {
    auto bad = DecodeThreadTally(out->tally.substr(0, cut));
    EXPECT_EQ(bad.status().code(), StatusCode::kDataLoss) << "cut at " << cut;
  }
  EXPECT_EQ(DecodeThreadTally(out->tally + "x").status().code(), StatusCode::kDataLoss);
}

TEST(ThreadTally, MergeOfOneIsIdentityAndMergeIsDeterministic) {
  auto job = Prepare(Spec(3 * 4096, 3));
  std::vector<ThreadTally> ts;
  for (int i = 0; i < 3; ++i) {
    auto out = job->RunTask(i, nullptr, nullptr);
    ASSERT_TRUE(out.ok());
    ts.push_back(*DecodeThreadTally(out->tally));
  }
  auto one = MergeThreadTallies({ts[0]});
  ASSERT_TRUE(one.ok());
  EXPECT_TRUE(*one == ts[0]);
  auto a = MergeThreadTallies(ts), b = MergeThreadTallies(ts);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(*a == *b);
  EXPECT_EQ(a->photons, 3 * 4096u);
  EXPECT_EQ(a->counters.photons, ts[0].counters.photons + ts[1].counters.photons + ts[2].counters.photons);
  // Tasks use distinct random streams.
  EXPECT_FALSE(ts[0] == ts[1]);
  // Mismatched layouts are refused.
  ThreadTally odd = ts[1];
  odd.volume.pop_back();
  EXPECT_EQ(MergeThreadTallies({ts[0], odd}).status().code(), StatusCode::kInternal);
}

TEST(ThreadRunner, RunTaskIsAPureFunctionOfSpecAndIndex) {
  auto a = Prepare(Spec(2 * 4096, 9)), b = Prepare(Spec(2 * 4096, 9));
  auto x = a->RunTask(1, nullptr, nullptr), y = b->RunTask(1, nullptr, nullptr);
  ASSERT_TRUE(x.ok() && y.ok());
  EXPECT_EQ(x->tally, y->tally);
}

TEST(ThreadRunner, PlanAndCacheKey) {
  auto j = Prepare(Spec(10000, 1), 4096);
  EXPECT_EQ(j->task_count(), 3);
  EXPECT_EQ(j->photons_planned(), 10000u);
  EXPECT_EQ(j->cache_key().size(), 64u);
  // Free text is not part of the key; physics, budget, seed and task size are.
  auto described = Spec(10000, 1);
  described.set_description("other words");
  described.mutable_thread()->set_description("same thread");
  EXPECT_EQ(Prepare(described, 4096)->cache_key(), j->cache_key());
  EXPECT_NE(Prepare(Spec(10001, 1), 4096)->cache_key(), j->cache_key());
  EXPECT_NE(Prepare(Spec(10000, 2), 4096)->cache_key(), j->cache_key());
  EXPECT_NE(Prepare(Spec(10000, 1), 2048)->cache_key(), j->cache_key());
  auto thicker = Spec(10000, 1);
  thicker.mutable_thread()->set_radius_um(61);
  EXPECT_NE(Prepare(thicker, 4096)->cache_key(), j->cache_key());
  auto forced = Spec(10000, 1);
  forced.set_forced_exits(5);
  EXPECT_NE(Prepare(forced, 4096)->cache_key(), j->cache_key());
  // Defaults filled in: an explicit default equals the unset field.
  auto explicit_default = Spec(10000, 1);
  explicit_default.mutable_thread()->mutable_surface()->set_roughness(0.3);
  EXPECT_EQ(Prepare(explicit_default, 4096)->cache_key(), j->cache_key());
}

// Tripwire: the cache key (thread_runner.cpp, ThreadPreparedJob::Init) encodes every field of the
// engine's job that affects a result. When one of these structs changes, check that every new
// field that changes results is encoded (or a stale result would be served for a new setting),
// then update the sizes here.
constexpr size_t kThreadJobSize = 624, kThreadModelSize = 64, kThreadBandSize = 40, kThreadSurfaceSize = 24,
                 kThreadEffectsSize = 200, kThreadAccuracySize = 24;  // x86-64, libstdc++
TEST(ThreadRunner, CacheKeyCoversTheEngineJob) {
  EXPECT_EQ(sizeof(thread::ThreadJob), kThreadJobSize) << "thread::ThreadJob changed";
  EXPECT_EQ(sizeof(thread::ThreadModel), kThreadModelSize) << "thread::ThreadModel changed";
  EXPECT_EQ(sizeof(thread::ThreadBand), kThreadBandSize) << "thread::ThreadBand changed";
  EXPECT_EQ(sizeof(thread::ThreadSurface), kThreadSurfaceSize) << "thread::ThreadSurface changed";
  EXPECT_EQ(sizeof(thread::ThreadEffects), kThreadEffectsSize) << "thread::ThreadEffects changed";
  EXPECT_EQ(sizeof(thread::ThreadAccuracy), kThreadAccuracySize) << "thread::ThreadAccuracy changed";
}

TEST(ThreadRunner, InvalidSpecNamesTheFieldUnderSpec) {
  auto s = Spec(10000, 1);
  s.mutable_thread()->set_radius_um(-1);
  auto p = MakeThreadJobRunner()->Prepare(s);
  ASSERT_EQ(p.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(p.status().message().rfind("spec.thread.radius_um", 0), 0u) << p.status().message();
  weft::v1::JobSpec empty;
  EXPECT_EQ(MakeThreadJobRunner()->Prepare(empty).status().code(), StatusCode::kInvalidArgument);
}

TEST(ThreadRunner, StopFlagCancelsATask) {
  auto j = Prepare(Spec(1'000'000, 1), 1'000'000);
  int calls = 0;
  auto r = j->RunTask(0, [&] { return ++calls > 0; }, nullptr);
  EXPECT_EQ(r.status().code(), StatusCode::kCancelled);
}

// The merge of 4 tasks estimates the same quantity as one run of 4x the photons: the
// energy-weighted difference of the two volume tables, relative to their combined standard
// errors, is O(1); we require the chi-square per cell (cells with both values > 0) to be within
// 5 sigma of its expectation 1 for the number of cells compared. That spread, sqrt(2 n), assumes
// nearly independent cells, which holds for the plain walk (about one tally per photon), hence
// forced_exits 0: with forced exits a photon adds to many cells, its tallies are correlated and
// the chi-square's spread is several times wider (seen: seed pairs at -0.7 to +5.5 of these
// sigmas with 2 forced exits, -1.2 to +1.2 without).
TEST(ThreadRunner, MergedTasksAgreeWithOneRunWithinMonteCarloError) {
  const uint64_t per = 8192;
  auto merged_spec = Spec(4 * per, 4), single_spec = Spec(4 * per, 5);  // other seed: independent
  merged_spec.set_forced_exits(0);
  single_spec.set_forced_exits(0);
  auto merged = Prepare(merged_spec, per);
  auto single = Prepare(single_spec, 4 * per);
  std::vector<ThreadTally> ts;
  for (int i = 0; i < 4; ++i) ts.push_back(*DecodeThreadTally(merged->RunTask(i, nullptr, nullptr)->tally));
  auto m = MergeThreadTallies(ts);
  auto s = DecodeThreadTally(single->RunTask(0, nullptr, nullptr)->tally);
  ASSERT_TRUE(m.ok() && s.ok());
  double chi2 = 0;
  int n = 0;
  for (size_t i = 0; i < m->volume.size(); ++i) {
    const double v2 = m->volume_se[i] * m->volume_se[i] + s->volume_se[i] * s->volume_se[i];
    if (!(m->volume[i] > 0 && s->volume[i] > 0 && v2 > 0)) continue;
    chi2 += (m->volume[i] - s->volume[i]) * (m->volume[i] - s->volume[i]) / v2;
    ++n;
  }
  ASSERT_GT(n, 100);
  // chi2 of n cells: mean n, sd sqrt(2n) (cells are nearly independent; heavy tails of sparse
  // cells make this approximate, hence 5 sigma).
  EXPECT_LT(std::abs(chi2 - n), 5 * std::sqrt(2.0 * n)) << "chi2 " << chi2 << " over " << n << " cells";
}

}  // namespace
}  // namespace weft::server
