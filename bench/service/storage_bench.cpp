// Throughput of weftd's storage foundations: job store claim/complete/checkpoint, blob write and
// verified read, SHA-256, cache-key encoding, result-cache lookups. Disk benchmarks report wall time
// (UseRealTime): their cost is waiting for the disk, not CPU. Arg "durable"/"fsync" = 1 runs
// with fsync on every commit (the defaults), 0 without (what the disk costs).
#include <cstring>
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "server/cache/canonical.h"
#include "server/cache/local_blob_store.h"
#include "server/cache/result_cache.h"
#include "server/cache/sha256.h"
#include "server/store/sqlite_job_store.h"

namespace weft::server {
namespace {

std::string FreshDir(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("weft_bench_" + name)).string();
  std::filesystem::remove_all(dir);
  return dir;
}

std::unique_ptr<SqliteJobStore> OpenStore(const std::string& dir, bool durable) {
  SqliteJobStoreOptions o;
  o.sqlite.durable = durable;
  return SqliteJobStore::Open(dir, o).value();
}

void BM_CreateJob(benchmark::State& state) {
  const std::string dir = FreshDir("create");
  auto store = OpenStore(dir, state.range(0) != 0);
  NewJob nj;
  nj.cache_key = Sha256Hex("k");
  nj.spec = std::string(2000, 's');
  nj.task_count = 16;
  for (auto _ : state) benchmark::DoNotOptimize(store->CreateJob(nj));
  state.SetItemsProcessed(state.iterations());
  store.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_CreateJob)->UseRealTime()->ArgName("durable")->Arg(0)->Arg(1)->Iterations(200)->Unit(benchmark::kMillisecond);

void BM_ClaimComplete(benchmark::State& state) {
  const std::string dir = FreshDir("claim");
  auto store = OpenStore(dir, state.range(0) != 0);
  NewJob nj;
  nj.cache_key = Sha256Hex("k");
  nj.spec = "s";
  nj.task_count = 100000;
  (void)store->CreateJob(nj);
  for (auto _ : state) {
    auto c = store->ClaimNextTask("w");
    benchmark::DoNotOptimize(store->CompleteTask((*c)->lease(), "tally", 1));
  }
  state.SetItemsProcessed(state.iterations());
  store.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ClaimComplete)->UseRealTime()->ArgName("durable")->Arg(0)->Arg(1)->Iterations(300)->Unit(benchmark::kMillisecond);

void BM_SaveCheckpoint64KiB(benchmark::State& state) {
  const std::string dir = FreshDir("ckpt");
  auto store = OpenStore(dir, state.range(0) != 0);
  NewJob nj;
  nj.cache_key = Sha256Hex("k");
  nj.spec = "s";
  (void)store->CreateJob(nj);
  auto c = store->ClaimNextTask("w");
  const std::string ckpt(64 << 10, 'c');
  int64_t photons = 0;
  for (auto _ : state) benchmark::DoNotOptimize(store->SaveCheckpoint((*c)->lease(), ckpt, ++photons));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(ckpt.size()));
  store.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_SaveCheckpoint64KiB)->UseRealTime()->ArgName("durable")->Arg(0)->Arg(1)->Iterations(200)->Unit(benchmark::kMillisecond);

void BM_BlobPut1MiB(benchmark::State& state) {
  const std::string dir = FreshDir("put");
  auto blobs = LocalBlobStore::Open(dir, LocalBlobStoreOptions{0, state.range(0) != 0}).value();
  std::string data(1 << 20, 'b');
  uint64_t n = 0;
  for (auto _ : state) {
    std::memcpy(data.data(), &n, sizeof n);  // new content each time: a real write
    ++n;
    benchmark::DoNotOptimize(blobs->Put(data));
  }
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(data.size()));
  blobs.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_BlobPut1MiB)->UseRealTime()->ArgName("fsync")->Arg(0)->Arg(1)->Iterations(100)->Unit(benchmark::kMillisecond);

void BM_BlobGetVerified1MiB(benchmark::State& state) {
  const std::string dir = FreshDir("get");
  auto blobs = LocalBlobStore::Open(dir).value();
  const std::string digest = *blobs->Put(std::string(1 << 20, 'g'));
  for (auto _ : state) benchmark::DoNotOptimize(blobs->Get(digest));
  state.SetBytesProcessed(state.iterations() * (int64_t{1} << 20));
  blobs.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_BlobGetVerified1MiB)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Sha256_1MiB(benchmark::State& state) {
  const std::string data(1 << 20, 'h');
  for (auto _ : state) benchmark::DoNotOptimize(Sha256Hex(data));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(data.size()));
}
BENCHMARK(BM_Sha256_1MiB)->Unit(benchmark::kMicrosecond);

// A spec-sized tree: a thread with 4 fibre layers, a 31-band grid, a 19x4 output grid.
void BM_CanonicalCacheKey(benchmark::State& state) {
  for (auto _ : state) {
    CanonicalEncoder e("weft-engine/1");
    e.BeginRecord("thread").Double("radius_um", 60).Double("twist_rad", 0.3);
    e.BeginList("layers");
    for (int l = 0; l < 4; ++l) {
      e.BeginRecord("").Double("radius_um", 5 + l).Double("n", 1.53).Double("k", 1e-6).Int("count", 6 * l + 1).End();
    }
    e.End().End();
    e.BeginList("wavelengths_nm");
    for (int b = 0; b < 31; ++b) e.Double("", 400 + 10 * b);
    e.End();
    e.BeginRecord("grid").Int("theta_i", 19).Int("phi_i", 4).Int("theta_o", 90).Int("phi_o", 180).End();
    e.Int("seed", 1);
    benchmark::DoNotOptimize(e.CacheKey());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CanonicalCacheKey)->Unit(benchmark::kMicrosecond);

// 100 directions x 10 bands, 4 KiB tallies each, all hits (each payload read and verified).
void BM_ResultCacheLookup1000Slots(benchmark::State& state) {
  const std::string dir = FreshDir("rc");
  auto blobs = LocalBlobStore::Open(dir + "/blobs", LocalBlobStoreOptions{0, false}).value();
  auto cache = ResultCache::Open(dir + "/results", blobs.get()).value();
  const std::string key = Sha256Hex("spec");
  std::vector<int32_t> dirs(100), bands(10);
  for (int d = 0; d < 100; ++d) dirs[d] = d;
  for (int b = 0; b < 10; ++b) bands[b] = b;
  for (int d : dirs) {
    for (int b : bands) (void)cache->Store(key, {d, b}, 1000, std::to_string(d * 100 + b) + std::string(4096, 't'));
  }
  for (auto _ : state) benchmark::DoNotOptimize(cache->Lookup(key, dirs, bands));
  state.SetItemsProcessed(state.iterations() * 1000);
  cache.reset();
  blobs.reset();
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ResultCacheLookup1000Slots)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace weft::server

BENCHMARK_MAIN();
