// ResultCache: cached results of jobs at the granularity issue 7 asks for, one entry per
// (incident direction index, band index) of a cache key, each with the photon count behind it.
//
// So that requests can share entries, the cache key (CanonicalEncoder) must describe the full
// problem (the physics, the output grid, the spectral grid, the model version) and must NOT
// include which directions and bands a request selects, nor its photon budget: those are
// the arguments of Lookup. Direction and band indices are indices into the key's full grids.
//   - A request that is a subset of a cached one is served entirely from hits.
//   - An overlapping request gets hits for the overlap and `missing` for the rest, which is all it
//     computes.
//   - A request for more photons than cached gets the cached tallies as `partial`: the engine
//     continues from them with new, independent random streams and stores the merged entry.
// An entry's payload is opaque here (the engine's serialised per-slot tally); it lives in the
// BlobStore, so identical payloads are stored once and every read is digest-verified.
//
// Consistency: entries whose blob was evicted or found corrupt are reported missing and their
// rows removed, so an evicted or corrupt result is recomputed, never served. Store keeps, per slot,
// the entry with the most photons (a late, less accurate Store does not replace a better entry).
//
// Files: <dir>/results.sqlite (WAL, synchronous=NORMAL: an entry lost in a power cut is only
// recomputed). Blobs: the BlobStore passed to Open (not owned; must outlive the cache).
// Errors: bad arguments -> InvalidArgument naming the field; storage -> Unavailable/DataLoss.
// Thread safety: all methods are safe to call concurrently (a mutex guards the index and stats).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/status.h"
#include "server/cache/blob_store.h"
#include "server/store/sqlite_db.h"

namespace weft::server {

struct ResultSlot {
  int32_t direction = 0;  // index of the incident direction in the key's output grid
  int32_t band = 0;       // index of the band in the key's spectral grid
  friend bool operator==(const ResultSlot&, const ResultSlot&) = default;
  friend auto operator<=>(const ResultSlot&, const ResultSlot&) = default;
  std::string ToString() const;
};

struct ResultEntry {
  ResultSlot slot;
  int64_t photons = 0;  // photons traced for this slot
  std::string digest;   // of payload
  std::string payload;  // verified bytes
};

struct CacheLookup {
  std::vector<ResultEntry> hits;     // photons >= min_photons: use as they are
  std::vector<ResultEntry> partial;  // cached with fewer photons than asked: continue from them
  std::vector<ResultSlot> missing;   // nothing usable cached: compute from scratch
  // Slots are in request order (directions outer, bands inner) within each list.
  std::string ToString() const;
};

struct ResultCacheStats {
  int64_t entries = 0;        // slots indexed now
  int64_t packs = 0;          // packs indexed now
  int64_t slot_hits = 0;      // counters since open, per requested slot
  int64_t slot_partial = 0;
  int64_t slot_misses = 0;
  int64_t stores = 0;
  int64_t dropped = 0;        // entries removed because their blob was evicted or corrupt
  std::string ToString() const;
};

class ResultCache {
 public:
  static StatusOr<std::unique_ptr<ResultCache>> Open(const std::string& dir, BlobStore* blobs);
  ~ResultCache();

  // Looks up every (direction, band) in directions x bands. REQUIRES: cache_key 64 lowercase hex;
  // directions and bands non-empty, without duplicates, each >= 0; min_photons >= 0.
  StatusOr<CacheLookup> Lookup(const std::string& cache_key, std::span<const int32_t> directions,
                               std::span<const int32_t> bands, int64_t min_photons = 0);

  // Stores a slot's payload (photons > 0). If the slot already holds an entry with more photons,
  // that entry is kept and this call changes nothing.
  Status Store(const std::string& cache_key, ResultSlot slot, int64_t photons, std::string_view payload);

  // The verified payload of an entry by its digest (as Lookup returned it), from the BlobStore:
  // NotFound if evicted, DataLoss if corrupt (then dropped by the store).
  StatusOr<std::string> Payload(const std::string& digest) const;

  // Packs: blobs that hold many slots of one key at once (the slice cache stores one per band and
  // job, slice_cache.h), indexed by (cache_key, digest) only; what a pack holds is the caller's
  // encoding. StorePack stores one (storing the same bytes again changes nothing); Packs returns
  // the verified payloads of a key's packs in the order they were first stored, dropping (and
  // counting in `dropped`) those whose blob was evicted or is corrupt.
  struct Pack {
    std::string digest;
    std::string payload;
  };
  Status StorePack(const std::string& cache_key, std::string_view payload);
  StatusOr<std::vector<Pack>> Packs(const std::string& cache_key);

  ResultCacheStats Stats() const;

 private:
  ResultCache(std::unique_ptr<SqliteDb> index, BlobStore* blobs);

  mutable std::mutex mu_;
  std::unique_ptr<SqliteDb> index_;  // guarded by mu_
  BlobStore* const blobs_;           // not owned; thread-safe itself
  ResultCacheStats stats_;           // guarded by mu_
};

}  // namespace weft::server
