// Deterministic parallel runner for photon batches.
//
// `photons` photons are split into batches of `batch_size` (the last one shorter). Batch b draws
// from Rng(seed, task, b) only, whichever worker runs it; each batch fills its own tally (made by
// `make_tally()`), and the tallies are merged into the result strictly in batch-index order. So
// the result is bit-identical for any number of threads (tests/transport/runner_test.cpp compares
// the bits for 1 and 2 threads).
//
// Workers are std::threads pulling batch indices from an atomic counter; threads == 1 runs in the
// calling thread. Completed batches that cannot be merged yet (a lower index still running) wait
// in a map; with equal-cost batches that holds about `threads` tallies.
// Cancellation: `cancel` (may be null) is polled before each batch; when set, workers stop taking
// batches and RunBatches returns Cancelled. `progress` (may be null) is called, under the merge
// lock, with (batches merged, total batches) after each merge.
//
// Tally requirements: movable, and `void Merge(const Tally&)`.
// run_batch(uint64_t batch, uint64_t count, Rng& rng, Tally* tally) must be safe to call from
// several threads at once on different tallies (it must not touch shared mutable state).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/base/rng.h"
#include "core/base/status.h"

namespace weft {

struct RunOptions {
  uint64_t seed = 1;
  uint64_t task = 0;
  uint64_t photons = 0;
  uint64_t batch_size = 1 << 14;
  int threads = 1;
  const std::atomic<bool>* cancel = nullptr;
  std::function<void(uint64_t, uint64_t)> progress;

  Status Validate() const {
    if (batch_size == 0) return InvalidArgument("batch_size", "must be > 0");
    if (threads < 1 || threads > 1024) return InvalidArgument("threads", "must be in [1, 1024]");
    return Status::Ok();
  }
};

template <typename Tally, typename MakeTally, typename RunBatch>
StatusOr<Tally> RunBatches(const RunOptions& opt, MakeTally&& make_tally, RunBatch&& run_batch) {
  WEFT_RETURN_IF_ERROR(opt.Validate());
  const uint64_t n_batches = (opt.photons + opt.batch_size - 1) / opt.batch_size;
  Tally total = make_tally();
  std::atomic<uint64_t> next{0};
  std::atomic<bool> cancelled{false};
  std::mutex mu;
  std::map<uint64_t, Tally> pending;  // guarded by mu
  uint64_t next_merge = 0;            // guarded by mu

  auto worker = [&] {
    for (;;) {
      if (opt.cancel && opt.cancel->load(std::memory_order_relaxed)) {
        cancelled = true;
        return;
      }
      const uint64_t b = next.fetch_add(1);
      if (b >= n_batches) return;
      const uint64_t first = b * opt.batch_size;
      const uint64_t count = std::min<uint64_t>(opt.batch_size, opt.photons - first);
      Tally t = make_tally();
      Rng rng(opt.seed, opt.task, b);
      run_batch(b, count, rng, &t);
      std::lock_guard<std::mutex> lock(mu);
      pending.emplace(b, std::move(t));
      while (!pending.empty() && pending.begin()->first == next_merge) {
        total.Merge(pending.begin()->second);
        pending.erase(pending.begin());
        ++next_merge;
        if (opt.progress) opt.progress(next_merge, n_batches);
      }
    }
  };
  if (opt.threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(opt.threads);
    for (int i = 0; i < opt.threads; ++i) pool.emplace_back(worker);
    for (auto& th : pool) th.join();
  }
  if (cancelled) return Cancelled("photon run cancelled after " + std::to_string(next_merge) +
                                  " of " + std::to_string(n_batches) + " batches");
  return total;
}

}  // namespace weft
