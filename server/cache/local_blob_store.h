// LocalBlobStore: a BlobStore in a local directory, with a byte cap and LRU eviction.
//
// Layout under `dir`:
//   objects/ab/abcdef...   one file per blob, named by its digest (fan-out by the first 2 hex chars)
//   tmp/                   Puts in progress; emptied on Open
//   index.sqlite           digest -> size, last access (WAL; synchronous=NORMAL, see below)
//
// Writing: bytes go to a file in tmp/, which is fsync'ed, renamed into objects/ and the directory
// fsync'ed, then indexed. A crash leaves at worst a stray temp file (removed on Open) or an
// unindexed object file (adopted on Open as least recently used). Open also drops index rows
// whose file is gone. The index is advisory (recency and sizes), so it is not fsync'ed, and the
// recency of Gets is batched in memory; losing the last updates in a crash only perturbs the
// eviction order. With options.fsync=false the blob files are not fsync'ed either (see below).
//
// Capacity: the sum of blob sizes (file payload bytes) is kept <= capacity_bytes. Not counted:
// the index, directory entries, filesystem block rounding, and temp files of Puts in progress.
// After each Put the least recently used blobs (by last Put or Get) are evicted until the sum
// fits; the blob just stored is never evicted by its own Put. A blob larger than the capacity is
// refused with ResourceExhausted. Lowering the capacity evicts on the next Open.
//
// Verification reads the whole blob: Get costs a read and a SHA-256 of its size (about 0.5 GB/s
// per core; see bench/service). Blobs are results of a few MB, served in chunks from memory.
//
// Thread safety: all methods are safe to call concurrently; a mutex guards the index and the
// counters; file reads and hashing run outside it. One process per directory (the index
// connection is not shared across processes).
#pragma once

#include <cstdint>
#include <memory>
#include <map>
#include <mutex>
#include <string>

#include "server/cache/blob_store.h"
#include "server/store/sqlite_db.h"

namespace weft::server {

struct LocalBlobStoreOptions {
  int64_t capacity_bytes = 0;  // 0 = unlimited
  // fsync each blob and its directory before it is indexed (a Put then survives power loss).
  // false skips both (about 20 ms per Put on this machine's disk): a power cut may then leave a
  // truncated or empty file under a blob's name, which the digest check on every read turns into
  // DataLoss and a recompute, so nothing wrong is ever served. Meant for stores of recomputable
  // entries (the per-slot result cache); a process crash loses nothing either way.
  bool fsync = true;
};

class LocalBlobStore final : public BlobStore {
 public:
  static StatusOr<std::unique_ptr<LocalBlobStore>> Open(const std::string& dir, LocalBlobStoreOptions options = {});
  ~LocalBlobStore() override;

  StatusOr<std::string> Put(std::string_view bytes) override;
  StatusOr<std::string> Get(const std::string& digest) override;
  StatusOr<bool> Contains(const std::string& digest) override;
  Status Remove(const std::string& digest) override;
  BlobStats Stats() const override;

  // Path of the file holding blob `digest` (whether or not it exists). For tests and tools.
  std::string PathOf(const std::string& digest) const;

 private:
  LocalBlobStore(std::string dir, LocalBlobStoreOptions options, std::unique_ptr<SqliteDb> index);
  Status ReconcileLocked();
  Status TouchLocked(const std::string& digest);
  Status FlushTouchesLocked();
  Status EvictLocked(const std::string& keep);
  // Removes file and row; adjusts totals. OK if already gone.
  Status DropLocked(const std::string& digest);
  StatusOr<int64_t> IndexedSizeLocked(const std::string& digest);

  const std::string dir_;
  const LocalBlobStoreOptions options_;
  mutable std::mutex mu_;
  std::unique_ptr<SqliteDb> index_;  // guarded by mu_
  BlobStats stats_;                  // guarded by mu_
  int64_t next_access_ = 1;          // guarded by mu_; recency clock (larger = more recent)
  // Recency updates not yet written to the index (written in one transaction before any eviction
  // decision, every kMaxPendingTouches, and on destruction), so a Get costs no index write.
  std::map<std::string, int64_t> pending_touches_;  // guarded by mu_
  int64_t next_temp_ = 0;            // guarded by mu_
};

}  // namespace weft::server
