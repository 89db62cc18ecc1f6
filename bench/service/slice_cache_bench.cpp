// The slice cache (issue 7; server/runner/slice_cache.h) at the default thread job's size: a
// 10-degree output grid (648 incident cells, 648 outgoing bins per cell) x 33 bands = 21,384 slots.
// Stores the slices of one such result and plans jobs from them (PlanFromSlices: index reads, blob
// reads, digest checks, decoding), in the two layouts: one blob and index row per slot (`layout`
// 0, what the cache did before packs; ResultCache::Store per slice) and one pack per band (1,
// StoreSlices). Wall time (UseRealTime: the cost includes the disk) and CPU time; the counter
// `disk_MB` is the slice cache's bytes on disk (blobs and index) after the store. Blobs without
// fsync, as weftd's slice cache. `fill_pct`: percentage of the outgoing bins that are non-zero
// (100: every bin, the size of a well-converged result; the sparse encoding stores only non-zeros).
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "server/cache/local_blob_store.h"
#include "server/cache/result_cache.h"
#include "server/cache/sha256.h"
#include "server/runner/slice_cache.h"

namespace weft::server {
namespace {

constexpr int32_t kCells = 648, kBins = 648, kBands = 33;
constexpr uint64_t kPhotons = 8192;

std::vector<std::string> Keys() {
  std::vector<std::string> k;
  for (int32_t b = 0; b < kBands; ++b) k.push_back(Sha256Hex("band " + std::to_string(b)));
  return k;
}

// The slices of one result, `fill_pct` % of the bins non-zero (fixed seed).
std::vector<CacheSlice> Slices(int fill_pct) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const std::vector<std::string> keys = Keys();
  std::vector<CacheSlice> out;
  for (int32_t b = 0; b < kBands; ++b)
    for (int32_t c = 0; c < kCells; ++c) {
      SliceTally t;
      t.photons = kPhotons;
      t.segments = {{0, kPhotons}};
      t.origin = Sha256Hex("the job that computed it");
      t.value.assign(kBins, 0.0);
      t.se.assign(kBins, 0.0);
      for (int32_t i = 0; i < kBins; ++i)
        if (u(rng) * 100 < fill_pct) {
          t.value[static_cast<size_t>(i)] = u(rng);
          t.se[static_cast<size_t>(i)] = 0.01 * u(rng);
        }
      out.push_back(CacheSlice{keys[static_cast<size_t>(b)], c, static_cast<int64_t>(kPhotons), EncodeSliceTally(t)});
    }
  return out;
}

// A job that asks for `cells` x `bands` of the keys (what PlanFromSlices reads of a PreparedJob).
class FakeJob : public PreparedJob, public SliceableJob {
 public:
  FakeJob(std::vector<int32_t> cells, const std::vector<int32_t>& bands) : cells_(std::move(cells)) {
    const std::vector<std::string> all = Keys();
    for (int32_t b : bands) keys_.push_back(all[static_cast<size_t>(b)]);
  }
  const std::string& cache_key() const override { return key_; }
  int32_t task_count() const override { return 0; }
  uint64_t photons_planned() const override { return 0; }
  StatusOr<TaskOutcome> RunTask(int32_t, const std::function<bool()>&, const TaskProgressFn&) const override {
    return FailedPrecondition("bench");
  }
  double CombinedError(const std::vector<double>&) const override { return 0; }
  StatusOr<JobOutputs> Finalize(const std::vector<std::string>&) const override { return FailedPrecondition("bench"); }
  const SliceableJob* sliceable() const override { return this; }
  const std::vector<std::string>& slice_keys() const override { return keys_; }
  const std::vector<int32_t>& slice_cells() const override { return cells_; }
  uint64_t slice_photons() const override { return kPhotons; }
  StatusOr<std::shared_ptr<const PreparedJob>> WithSlicePlan(const weft::v1::SlicePlan&,
                                                             std::vector<CachedSlice> cached) const override {
    benchmark::DoNotOptimize(cached.data());
    return std::shared_ptr<const PreparedJob>();
  }

 private:
  std::string key_ = Sha256Hex("a later job");
  std::vector<std::string> keys_;
  std::vector<int32_t> cells_;
};

struct Cache {
  std::string dir;
  std::unique_ptr<LocalBlobStore> blobs;
  std::unique_ptr<ResultCache> cache;
  explicit Cache(const std::string& name) {
    dir = (std::filesystem::temp_directory_path() / ("weft_bench_slices_" + name)).string();
    std::filesystem::remove_all(dir);
    LocalBlobStoreOptions o;
    o.fsync = false;
    blobs = std::move(LocalBlobStore::Open(dir + "/blobs", o)).value();
    cache = std::move(ResultCache::Open(dir, blobs.get())).value();
  }
  ~Cache() {
    cache.reset();
    blobs.reset();
    std::filesystem::remove_all(dir);
  }
  double DiskMB() const {
    uintmax_t n = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
      if (e.is_regular_file()) n += e.file_size();
    return static_cast<double>(n) / 1e6;
  }
};

Status Store(ResultCache& cache, const std::vector<CacheSlice>& slices, bool packs) {
  if (packs) return StoreSlices(cache, slices);
  for (const CacheSlice& s : slices) WEFT_RETURN_IF_ERROR(cache.Store(s.key, ResultSlot{s.cell, 0}, s.photons, s.payload));
  return Status::Ok();
}

void BM_StoreDefaultJob(benchmark::State& state) {
  const bool packs = state.range(0) != 0;
  const std::vector<CacheSlice> slices = Slices(static_cast<int>(state.range(1)));
  double mb = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto c = std::make_unique<Cache>("store");
    state.ResumeTiming();
    if (Status st = Store(*c->cache, slices, packs); !st.ok()) state.SkipWithError(st.ToString().c_str());
    state.PauseTiming();
    mb = c->DiskMB();
    c.reset();
    state.ResumeTiming();
  }
  state.counters["disk_MB"] = mb;
  state.counters["slots"] = static_cast<double>(slices.size());
}

// Plans a job of `cells` x `bands` from a cache holding the default job's slices.
void PlanBench(benchmark::State& state, std::vector<int32_t> cells, const std::vector<int32_t>& bands) {
  const bool packs = state.range(0) != 0;
  Cache c("plan");
  if (Status st = Store(*c.cache, Slices(static_cast<int>(state.range(1))), packs); !st.ok()) {
    state.SkipWithError(st.ToString().c_str());
    return;
  }
  const FakeJob job(std::move(cells), bands);
  for (auto _ : state) {
    auto d = PlanFromSlices(job, *c.cache);
    if (!d.ok() || d->hits != static_cast<int64_t>(job.slice_cells().size() * bands.size())) {
      state.SkipWithError(d.ok() ? d->ToString().c_str() : d.status().ToString().c_str());
      break;
    }
  }
  state.counters["disk_MB"] = c.DiskMB();
}

void BM_PlanDefaultJob(benchmark::State& state) {  // every slot: a resubmit with new photons served
  std::vector<int32_t> cells(kCells), bands(kBands);
  for (int32_t i = 0; i < kCells; ++i) cells[static_cast<size_t>(i)] = i;
  for (int32_t b = 0; b < kBands; ++b) bands[static_cast<size_t>(b)] = b;
  PlanBench(state, cells, bands);
}

void BM_PlanSubset(benchmark::State& state) {  // 2 incident directions x 3 bands
  PlanBench(state, {100, 400}, {0, 16, 32});
}

// Args: layout (0 slot per blob, 1 packs), fill_pct.
BENCHMARK(BM_StoreDefaultJob)->ArgNames({"layout", "fill_pct"})->Args({0, 10})->Args({1, 10})->Args({1, 100})
    ->UseRealTime()->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDefaultJob)->ArgNames({"layout", "fill_pct"})->Args({0, 10})->Args({1, 10})->Args({1, 100})
    ->UseRealTime()->Iterations(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanSubset)->ArgNames({"layout", "fill_pct"})->Args({0, 10})->Args({1, 10})->Args({1, 100})
    ->UseRealTime()->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace weft::server

BENCHMARK_MAIN();
