// BlobStore: a content-addressed store of immutable byte strings (results: the EXR and summary of
// a job, per-(direction, band) tallies of the result cache). A blob is named by the lowercase hex
// SHA-256 of its bytes, so equal content is stored once and a name can be checked against the
// bytes it returns.
//
// Promises every implementation keeps:
//   - Nothing half-written is ever visible: a blob is either absent or complete.
//   - Every Get verifies the digest. A blob whose bytes no longer match its name is deleted and
//     Get returns DataLoss, so the caller recomputes; corrupt bytes are never returned.
//   - Blobs may disappear at any time by eviction (capacity) or corruption: a name is a hint,
//     never a guarantee. Get of an absent blob is NotFound.
// Errors: a malformed digest -> InvalidArgument("digest", ...); a blob larger than the capacity ->
// ResourceExhausted; storage failures -> Unavailable; index corruption -> DataLoss.
// Thread safety: every method may be called concurrently from any thread.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "core/base/status.h"

namespace weft::server {

struct BlobStats {
  int64_t entries = 0;         // blobs stored now
  int64_t bytes = 0;           // their total size (what counts against capacity)
  int64_t capacity_bytes = 0;  // the cap (0 = no cap)
  // Counters since the store was opened (not persisted):
  int64_t hits = 0;            // Gets that returned a verified blob
  int64_t misses = 0;          // Gets of an absent blob
  int64_t puts = 0;            // Puts (including ones that found the blob already stored)
  int64_t evictions = 0;       // blobs removed to respect the capacity
  int64_t corrupt_drops = 0;   // blobs deleted because their bytes did not match their digest

  std::string ToString() const;
};

class BlobStore {
 public:
  virtual ~BlobStore() = default;

  // Stores `bytes` durably and returns their digest. Storing content that is already present
  // returns the same digest and keeps one copy (it refreshes its recency; it does not re-read the
  // stored copy, so if that copy was damaged on disk the next Get drops it as DataLoss).
  virtual StatusOr<std::string> Put(std::string_view bytes) = 0;
  // The verified bytes of blob `digest` (see the promises above). Refreshes its recency.
  virtual StatusOr<std::string> Get(const std::string& digest) = 0;
  // Whether the blob is indexed (no read, no verification, no recency change, no stats).
  virtual StatusOr<bool> Contains(const std::string& digest) = 0;
  // Deletes a blob; NotFound if absent.
  virtual Status Remove(const std::string& digest) = 0;
  virtual BlobStats Stats() const = 0;
};

}  // namespace weft::server
