// The slice cache (issue 7): results stored per incident cell and band, so that a request that is
// a subset of cached results is served from them, an overlapping one computes only what is
// missing, and one asking for more photons than cached continues from the cached tallies with new,
// independent random streams. docs/server.md ("Cache") and docs/service-storage.md explain it.
//
// A slice is (slice key, incident cell): the slice key is the hash of everything that affects one
// band's volume estimate except the selection and the photon budget (thread_runner.cpp); the
// payload is a SliceTally (thread_slices.h). A finished job stores its slices as one pack per slice
// key (all its cells of that band in one blob, ResultCache::StorePack), so a full-size job costs one
// blob and one index row per band; the accounting stays per slot: a lookup reads the key's packs'
// indexes, takes per requested cell the slice with the most photons and decodes only those. Slots
// stored one per blob (ResultCache entries, band index 0; before packs) are still read. Accuracy is
// counted in photons: a slice with at least the job's photon budget serves it. A plan's `digest`
// names the blob holding the slice (a pack, or a one-slot blob).
//
// At submit, PlanFromSlices sorts the job's slots (requested cells x bands) into cached (enough
// photons), partial (fewer) and missing, and decides:
//   - kUncached: nothing cached, or the job cannot use slices (a target error or time budget, no
//     volume part, too many slots), or every slot was cached by this very job (same cache key:
//     its result blobs were lost, and a full recompute gives the same bytes again): the job runs
//     as planned by its runner, unchanged.
//   - kServed: every slot cached: `job` (no tasks) assembles the result, no photon is traced.
//   - kPlanned: `job` traces only the missing and partial slots (GroupSliceRuns), and merges them
//     with the cached slices. `plan` is stored with the job (StoredJob.slice_plan), so a job
//     resumed after a crash computes and merges exactly the same (RestoreSlicePlan), whatever the
//     cache holds by then; a cached slice evicted meanwhile fails the job (DATA_LOSS, resubmit).
// Finished jobs return their new slices in JobOutputs::slices; StoreSlices records them.
//
// Thread safety: the functions are safe to call concurrently (ResultCache is).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "server/cache/result_cache.h"
#include "server/runner/job_runner.h"
#include "server/runner/thread_slices.h"
#include "weft/v1/server_internal.pb.h"

namespace weft::server {

// Jobs with more slots than this skip the slice cache. A stored job costs one blob and one index
// row per band (a pack, thread_slices.h), so the limit is the size of the plan stored with a
// planned job (StoredJob.slice_plan: about 75 bytes per cached slot, ~10 MB at the limit) and the
// plan's memory, not storage: 131,072 slots hold a 5-degree grid (2,592 incident cells) x 33 bands.
inline constexpr size_t kMaxSlicesPerJob = size_t{1} << 17;

struct CachedSlice {
  int32_t cell = 0;
  int32_t band = 0;  // index into the job's band list
  std::string digest;
  SliceTally tally;
};

// What a PreparedJob offers the slice cache (PreparedJob::sliceable()).
class SliceableJob {
 public:
  virtual ~SliceableJob() = default;
  // One slice key per band of the job, in the job's band order.
  virtual const std::vector<std::string>& slice_keys() const = 0;
  // The incident cells the job asks for (indices into the full output grid), ascending.
  virtual const std::vector<int32_t>& slice_cells() const = 0;
  // The photons every slot must have.
  virtual uint64_t slice_photons() const = 0;
  // The job that traces plan.runs and assembles the result with `cached` (the slices of every
  // requested slot that a run does not compute from scratch).
  virtual StatusOr<std::shared_ptr<const PreparedJob>> WithSlicePlan(const weft::v1::SlicePlan& plan,
                                                                     std::vector<CachedSlice> cached) const = 0;
};

struct SliceDecision {
  enum Kind { kUncached, kServed, kPlanned };
  Kind kind = kUncached;
  std::shared_ptr<const PreparedJob> job;  // kServed, kPlanned
  weft::v1::SlicePlan plan;
  int64_t hits = 0, partial = 0, missing = 0;  // slots
  std::string ToString() const;
};

StatusOr<SliceDecision> PlanFromSlices(const PreparedJob& job, ResultCache& cache);

// The planned job of a stored plan (after a restart), with the cached slices read back.
StatusOr<std::shared_ptr<const PreparedJob>> RestoreSlicePlan(const PreparedJob& job,
                                                              const weft::v1::SlicePlan& plan, ResultCache& cache);

// Stores a finished job's slices. Returns the first error (the others are still tried).
Status StoreSlices(ResultCache& cache, const std::vector<CacheSlice>& slices);

}  // namespace weft::server
