// The slice cache (issue 7; server/runner/slice_cache.h) below the service: slice tallies
// round-trip and merge, the grouping of missing slots into runs, and the thread runner's planned
// jobs: a continuation (N cached + N new photons) is as accurate as a fresh 2N-photon run and
// agrees with it within error, its new part uses independent random streams, and a planned job's
// result does not depend on the number of threads.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>

#include "proto/convert/thread_convert.h"
#include "server/cache/local_blob_store.h"
#include "server/runner/slice_cache.h"
#include "server/runner/thread_slices.h"
#include "tests/server/temp_dir.h"
#include "tests/support/stats.h"

namespace weft::server {
namespace {

TEST(SliceTally, EncodeDecodeMergeAndStreams) {
  SliceTally a{100, {1.0, 0.0, 3.0}, {0.1, 0.0, 0.3}, {{0, 100}}};
  SliceTally b{300, {2.0, 0.5, 3.0}, {0.2, 0.05, 0.1}, {{100, 300}}};
  auto back = DecodeSliceTally(EncodeSliceTally(a));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == a);
  const std::string enc = EncodeSliceTally(b);
  for (size_t cut : {size_t{0}, size_t{5}, enc.size() / 2, enc.size() - 1})
    EXPECT_EQ(DecodeSliceTally(enc.substr(0, cut)).status().code(), StatusCode::kDataLoss) << cut;
  auto m = MergeSliceTallies(a, b);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->photons, 400u);
  EXPECT_DOUBLE_EQ(m->value[0], (100 * 1.0 + 300 * 2.0) / 400);
  EXPECT_DOUBLE_EQ(m->se[0], std::sqrt(std::pow(100 * 0.1, 2) + std::pow(300 * 0.2, 2)) / 400);
  EXPECT_EQ(m->segments, (std::vector<SliceSegment>{{0, 100}, {100, 300}}));
  // A stream used twice would merge correlated estimates: refused.
  EXPECT_EQ(MergeSliceTallies(*m, a).status().code(), StatusCode::kInvalidArgument);
  SliceTally odd = b;
  odd.value.pop_back();
  odd.se.pop_back();
  EXPECT_EQ(MergeSliceTallies(a, odd).status().code(), StatusCode::kInvalidArgument);
}

TEST(GroupSliceRuns, RectanglesOfEqualNeed) {
  // cells 3, 5, 7 x bands 0..2; cached: cell 3 all bands at 100 (hits), cell 5 band 0 at 40
  // (partial), cell 7 band 2 at 100 (hit). Target 100.
  const std::vector<int32_t> cells{3, 5, 7};
  std::map<std::pair<size_t, int32_t>, uint64_t> have{{{0, 0}, 100}, {{0, 1}, 100}, {{0, 2}, 100},
                                                      {{1, 0}, 40}, {{2, 2}, 100}};
  auto runs = GroupSliceRuns(cells, 3, 100, [&](size_t c, int32_t b) {
    auto it = have.find({c, b});
    return it == have.end() ? uint64_t{0} : it->second;
  });
  // Missing (have 0): cell 5 bands {1, 2}; cell 7 bands {0, 1}: different band sets, two runs.
  // Partial (have 40): cell 5 band 0, 60 more photons at stream 40.
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0], (SliceRun{{5}, {1, 2}, 100, 0}));
  EXPECT_EQ(runs[1], (SliceRun{{7}, {0, 1}, 100, 0}));
  EXPECT_EQ(runs[2], (SliceRun{{5}, {0}, 60, 40}));
  // The same band set over several cells is one run.
  auto one = GroupSliceRuns(cells, 2, 10, [](size_t, int32_t b) { return b == 0 ? uint64_t{10} : uint64_t{0}; });
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], (SliceRun{{3, 5, 7}, {1}, 10, 0}));
  EXPECT_TRUE(GroupSliceRuns(cells, 2, 10, [](size_t, int32_t) { return uint64_t{10}; }).empty());
}

weft::v1::JobSpec Spec(uint64_t photons, uint64_t seed) {
  auto s = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 60,
      "medium": {"host_index": 1.557,
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 650]},
    "output_grid": {"resolution_deg": 30},
    "effects": {"surface": false}})");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  s->mutable_accuracy()->set_photons(photons);
  s->set_seed(seed);
  return *s;
}

std::shared_ptr<const PreparedJob> Prepare(const weft::v1::JobSpec& spec) {
  RunnerOptions o;
  o.photons_per_task = 4096;
  auto p = MakeThreadJobRunner(o)->Prepare(spec);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? *p : nullptr;
}

// A cache in a temporary directory.
struct Cache {
  testing::TempDir dir;
  std::unique_ptr<LocalBlobStore> blobs;
  std::unique_ptr<ResultCache> cache;
  Cache() {
    LocalBlobStoreOptions o;
    o.fsync = false;
    blobs = std::move(LocalBlobStore::Open(dir.Sub("blobs"), o)).value();
    cache = std::move(ResultCache::Open(dir.Sub("index"), blobs.get())).value();
  }
};

// The slices of a finished job of `job`'s bands, by (cell, band index).
std::map<std::pair<int32_t, size_t>, SliceTally> Slices(const JobOutputs& out, const PreparedJob& job) {
  const auto& keys = job.sliceable()->slice_keys();
  std::map<std::pair<int32_t, size_t>, SliceTally> m;
  for (const CacheSlice& s : out.slices) {
    const size_t b = static_cast<size_t>(std::find(keys.begin(), keys.end(), s.key) - keys.begin());
    EXPECT_LT(b, keys.size());
    m[{s.cell, b}] = *DecodeSliceTally(s.payload);
  }
  return m;
}

TEST(SliceCache, ContinuationIsAsAccurateAsAFreshRunWithTheTotalPhotons) {
  constexpr uint64_t N = 16384;
  Cache c;
  // N photons, stored as slices.
  auto first = Prepare(Spec(N, 5));
  auto out1 = RunJobInProcess(*first, 2);
  ASSERT_TRUE(out1.ok()) << out1.status().ToString();
  ASSERT_EQ(out1->slices.size(), 72u * 2u);  // 30-degree grid: 6 x 12 incident cells, 2 bands
  ASSERT_TRUE(StoreSlices(*c.cache, out1->slices).ok());
  EXPECT_EQ(c.cache->Stats().packs, 2);  // one pack per band, no per-slot entries
  EXPECT_EQ(c.cache->Stats().entries, 0);
  // 2N photons of the same spec: every slot is partial, one run of N more photons at stream N.
  auto second = Prepare(Spec(2 * N, 5));
  auto d = PlanFromSlices(*second, *c.cache);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->kind, SliceDecision::kPlanned) << d->ToString();
  EXPECT_EQ(d->partial, 144);
  ASSERT_EQ(d->plan.runs_size(), 1);
  EXPECT_EQ(d->plan.runs(0).cells_size(), 72);
  EXPECT_EQ(d->plan.runs(0).bands_size(), 2);
  EXPECT_EQ(d->plan.runs(0).stream(), N);
  EXPECT_EQ(d->plan.runs(0).photons(), N);
  EXPECT_EQ(d->job->photons_planned(), N);
  auto cont = RunJobInProcess(*d->job, 2);
  ASSERT_TRUE(cont.ok()) << cont.status().ToString();
  ASSERT_TRUE(cont->photons_traced.has_value());
  EXPECT_EQ(*cont->photons_traced, N);
  EXPECT_EQ(cont->photons, 2 * N);
  // A fresh, independent 2N-photon run (another seed).
  auto fresh_job = Prepare(Spec(2 * N, 6));
  auto fresh = RunJobInProcess(*fresh_job, 2);
  ASSERT_TRUE(fresh.ok()) << fresh.status().ToString();

  auto s1 = Slices(*out1, *first), sc = Slices(*cont, *second), sf = Slices(*fresh, *fresh_job);
  ASSERT_EQ(sc.size(), 144u);
  // Per outgoing bin with a well-measured value in all three (relative error < 20 %, so the
  // estimates are near normal): z of continuation vs fresh, and log ratios of the standard
  // errors. Folding makes four cells share each tally: duplicates (equal bits) count once.
  std::set<std::pair<long long, long long>> seen;
  double chi2 = 0, chi2_first = 0;
  int dof = 0;
  std::vector<double> log_cont, log_first;  // log(se_cont / se_fresh), log(se_first / se_fresh)
  for (const auto& [slot, c2] : sc) {
    const SliceTally& f = sf.at(slot);
    const SliceTally& o = s1.at(slot);
    // Independent streams: the continuation is the cached part plus a new part at stream N.
    ASSERT_EQ(c2.segments, (std::vector<SliceSegment>{{0, o.photons}, {o.photons, c2.photons - o.photons}}));
    for (size_t i = 0; i < c2.value.size(); ++i) {
      if (!(c2.value[i] > 0 && f.value[i] > 0 && o.value[i] > 0)) continue;
      if (c2.se[i] > 0.2 * c2.value[i] || f.se[i] > 0.2 * f.value[i] || o.se[i] > 0.2 * o.value[i]) continue;
      // Mirror cells differ in the last bits (their solid angles are computed apart).
      if (!seen.insert({std::llround(std::log(c2.value[i]) * 1e8), std::llround(std::log(f.value[i]) * 1e8)}).second)
        continue;
      const double z = (c2.value[i] - f.value[i]) / std::hypot(c2.se[i], f.se[i]);
      chi2 += z * z;
      ++dof;
      const double z1 = (o.value[i] - f.value[i]) / std::hypot(o.se[i], f.se[i]);
      chi2_first += z1 * z1;
      log_cont.push_back(std::log(c2.se[i] / f.se[i]));
      log_first.push_back(std::log(o.se[i] / f.se[i]));
    }
  }
  ASSERT_GT(dof, 100) << "too few well-measured bins for the test";
  // The estimates agree within their errors: chi-square of the differences.
  const double p = weft::testing::GammaQ(0.5 * dof, 0.5 * chi2);
  EXPECT_GT(p, 1e-3) << "chi2 " << chi2 << " dof " << dof << " (N-photon run vs fresh: " << chi2_first << ")";
  // Standard errors: mean log ratio with its own standard error (t-test). The continuation's
  // must be 0 (as accurate as 2N photons); the cached N-photon run's must be log sqrt(2) (so the
  // test can tell the two apart).
  auto mean_se = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    for (double x : v) q += (x - m) * (x - m);
    return std::pair<double, double>{m, std::sqrt(q / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()))};
  };
  const auto [mc, ec] = mean_se(log_cont);
  const auto [m1, e1] = mean_se(log_first);
  std::printf("continuation vs fresh 2N: %d bins, chi2 %.1f (N-photon run vs fresh: %.1f), "
              "mean log(se ratio) %.4f +- %.4f (N-photon run: %.4f +- %.4f, log sqrt 2 = 0.3466)\n",
              dof, chi2, chi2_first, mc, ec, m1, e1);
  EXPECT_LT(std::abs(mc), 5 * ec) << "continued se / fresh se: exp(" << mc << " +- " << ec << ")";
  EXPECT_LT(std::abs(m1 - 0.5 * std::log(2.0)), 5 * e1) << "N-photon se / fresh se: exp(" << m1 << " +- " << e1 << ")";
  EXPECT_GT(m1 - mc, 10 * std::hypot(ec, e1)) << "the test cannot tell N from 2N photons";
}

TEST(SliceCache, TheContinuedPartIsNotACopyAndPlannedJobsAreDeterministic) {
  constexpr uint64_t N = 8192;
  Cache c;
  auto first = Prepare(Spec(N, 7));
  auto out1 = RunJobInProcess(*first, 1);
  ASSERT_TRUE(out1.ok());
  ASSERT_TRUE(StoreSlices(*c.cache, out1->slices).ok());
  auto second = Prepare(Spec(2 * N, 7));
  auto d = PlanFromSlices(*second, *c.cache);
  ASSERT_TRUE(d.ok() && d->kind == SliceDecision::kPlanned);
  auto a = RunJobInProcess(*d->job, 1), b = RunJobInProcess(*d->job, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->exr, b->exr);
  EXPECT_EQ(a->summary, b->summary);
  // The new part, recovered from the merge: new = (N_total v - N_cached v_cached) / N_new. A copy of
  // the cached streams would make it equal to the cached part in every bin.
  auto s1 = Slices(*out1, *first), s2 = Slices(*a, *second);
  int compared = 0, equal = 0;
  for (const auto& [slot, m] : s2) {
    const SliceTally& o = s1.at(slot);
    const double nn = static_cast<double>(m.photons - o.photons);
    for (size_t i = 0; i < m.value.size(); ++i) {
      if (!(o.value[i] > 0)) continue;
      const double fresh_part = (static_cast<double>(m.photons) * m.value[i] - static_cast<double>(o.photons) * o.value[i]) / nn;
      ++compared;
      if (std::abs(fresh_part - o.value[i]) <= 1e-9 * o.value[i]) ++equal;
    }
  }
  ASSERT_GT(compared, 100);
  EXPECT_LT(equal, compared / 100) << equal << " of " << compared << " bins equal to the cached part";
  // A restored plan (as after a restart) gives the same job.
  auto restored = RestoreSlicePlan(*Prepare(Spec(2 * N, 7)), d->plan, *c.cache);
  ASSERT_TRUE(restored.ok()) << restored.status().ToString();
  auto r = RunJobInProcess(**restored, 2);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->exr, a->exr);
}

TEST(SliceCache, JobsThatCannotOrNeedNotUseSlices) {
  Cache c;
  auto spec = Spec(4096, 1);
  spec.mutable_accuracy()->set_target_error(0.05);  // stops early: photons say nothing
  auto p = Prepare(spec);
  EXPECT_EQ(p->sliceable(), nullptr);
  auto d = PlanFromSlices(*p, *c.cache);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, SliceDecision::kUncached);
  spec = Spec(4096, 1);
  spec.mutable_effects()->set_volume(weft::v1::ThreadEffects::NONE);
  EXPECT_EQ(Prepare(spec)->sliceable(), nullptr);
  // Nothing cached yet: the job runs as planned by the runner.
  d = PlanFromSlices(*Prepare(Spec(4096, 1)), *c.cache);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, SliceDecision::kUncached);
  EXPECT_EQ(d->missing, 144);
  // Every slot cached by this very job (its result blobs lost): recomputed in full, so the spec
  // gets the same bytes again; a subset of it is served.
  auto job = Prepare(Spec(4096, 1));
  auto out = RunJobInProcess(*job, 1);
  ASSERT_TRUE(out.ok());
  ASSERT_TRUE(StoreSlices(*c.cache, out->slices).ok());
  d = PlanFromSlices(*job, *c.cache);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, SliceDecision::kUncached);
  EXPECT_EQ(d->hits, 144);
  auto subset = Spec(4096, 1);
  subset.mutable_effects()->add_band_wavelengths_nm(650);
  d = PlanFromSlices(*Prepare(subset), *c.cache);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->kind, SliceDecision::kServed);
  EXPECT_EQ(d->hits, 72);
  EXPECT_EQ(d->job->task_count(), 0);
}

TEST(SlicePack, IndexAndSlicesRoundTrip) {
  const SliceTally a{100, {1.0, 0.0, 3.0}, {0.1, 0.0, 0.3}, {{0, 100}}, "x"};
  const SliceTally b{300, {2.0, 0.5, 3.0}, {0.2, 0.05, 0.1}, {{0, 100}, {100, 200}}, "y"};
  auto pack = EncodeSlicePack({{9, 300, EncodeSliceTally(b)}, {4, 100, EncodeSliceTally(a)}});
  ASSERT_TRUE(pack.ok()) << pack.status().ToString();
  EXPECT_TRUE(IsSlicePack(*pack));
  EXPECT_FALSE(IsSlicePack(EncodeSliceTally(a)));
  auto index = DecodeSlicePackIndex(*pack);
  ASSERT_TRUE(index.ok()) << index.status().ToString();
  ASSERT_EQ(index->size(), 2u);
  EXPECT_EQ((*index)[0].cell, 4);  // sorted by cell
  EXPECT_EQ((*index)[0].photons, 100u);
  EXPECT_EQ((*index)[1].cell, 9);
  EXPECT_TRUE(*SliceFromPack(*pack, 4) == a);
  EXPECT_TRUE(*SliceFromPack(*pack, 9) == b);
  EXPECT_EQ(SliceFromPack(*pack, 5).status().code(), StatusCode::kNotFound);
  for (size_t cut : {size_t{3}, size_t{12}, size_t{40}, pack->size() - 1})
    EXPECT_EQ(DecodeSlicePackIndex(pack->substr(0, cut)).status().code(), StatusCode::kDataLoss) << cut;
  // An index whose photons disagree with the slice: DataLoss.
  auto lying = EncodeSlicePack({{4, 101, EncodeSliceTally(a)}});
  EXPECT_EQ(SliceFromPack(*lying, 4).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(EncodeSlicePack({{4, 100, "p"}, {4, 100, "q"}}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(EncodeSlicePack({{-1, 100, "p"}}).status().code(), StatusCode::kInvalidArgument);
}

TEST(ResultCachePacks, StoredInOrderOnceAndDroppedWhenEvicted) {
  Cache c;
  const std::string key = std::string(64, 'a');
  ASSERT_TRUE(c.cache->StorePack(key, "first").ok());
  ASSERT_TRUE(c.cache->StorePack(key, "second").ok());
  ASSERT_TRUE(c.cache->StorePack(key, "first").ok());  // the same bytes again: no new pack
  ASSERT_TRUE(c.cache->StorePack(std::string(64, 'b'), "other").ok());
  EXPECT_EQ(c.cache->Stats().packs, 3);
  auto packs = c.cache->Packs(key);
  ASSERT_TRUE(packs.ok()) << packs.status().ToString();
  ASSERT_EQ(packs->size(), 2u);
  EXPECT_EQ((*packs)[0].payload, "first");
  EXPECT_EQ((*packs)[1].payload, "second");
  EXPECT_EQ(*c.cache->Payload((*packs)[1].digest), "second");
  // An evicted pack is not returned, and its row is dropped.
  ASSERT_TRUE(c.blobs->Remove((*packs)[0].digest).ok());
  packs = c.cache->Packs(key);
  ASSERT_TRUE(packs.ok());
  ASSERT_EQ(packs->size(), 1u);
  EXPECT_EQ((*packs)[0].payload, "second");
  EXPECT_EQ(c.cache->Stats().packs, 2);
  EXPECT_EQ(c.cache->Stats().dropped, 1);
  EXPECT_EQ(c.cache->Packs("bad").status().code(), StatusCode::kInvalidArgument);
}

// Slices stored one per blob (the layout before packs) are still planned from and restored, and
// give the same job as the same slices in packs.
TEST(SliceCache, SlotsStoredOnePerBlobAreStillUsed) {
  constexpr uint64_t N = 4096;
  Cache legacy, packed;
  auto first = Prepare(Spec(N, 8));
  auto out1 = RunJobInProcess(*first, 2);
  ASSERT_TRUE(out1.ok());
  for (const CacheSlice& s : out1->slices)
    ASSERT_TRUE(legacy.cache->Store(s.key, ResultSlot{s.cell, 0}, s.photons, s.payload).ok());
  ASSERT_TRUE(StoreSlices(*packed.cache, out1->slices).ok());
  auto second = Prepare(Spec(2 * N, 8));
  auto dl = PlanFromSlices(*second, *legacy.cache), dp = PlanFromSlices(*second, *packed.cache);
  ASSERT_TRUE(dl.ok() && dp.ok());
  EXPECT_EQ(dl->kind, SliceDecision::kPlanned) << dl->ToString();
  EXPECT_EQ(dl->partial, 144);
  EXPECT_EQ(dp->partial, 144);
  ASSERT_EQ(dl->plan.cached_size(), dp->plan.cached_size());
  std::set<std::string> legacy_digests, pack_digests;
  for (const auto& x : dl->plan.cached()) legacy_digests.insert(x.digest());
  for (const auto& x : dp->plan.cached()) pack_digests.insert(x.digest());
  EXPECT_EQ(legacy_digests.size(), 144u);  // a blob per slot
  EXPECT_EQ(pack_digests.size(), 2u);      // a pack per band
  auto rl = RestoreSlicePlan(*Prepare(Spec(2 * N, 8)), dl->plan, *legacy.cache);
  ASSERT_TRUE(rl.ok()) << rl.status().ToString();
  auto a = RunJobInProcess(**rl, 2), b = RunJobInProcess(*dp->job, 2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->exr, b->exr);
}

}  // namespace
}  // namespace weft::server
