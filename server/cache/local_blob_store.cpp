#include "server/cache/local_blob_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <spdlog/spdlog.h>

#include "server/cache/sha256.h"

namespace weft::server {
namespace fs = std::filesystem;
namespace {

constexpr Migration kIndexMigrations[] = {
    {1, "blob index",
     "CREATE TABLE blobs (digest TEXT PRIMARY KEY, size INTEGER NOT NULL, last_access INTEGER NOT NULL);"
     "CREATE INDEX blobs_by_access ON blobs(last_access);"},
};

Status Errno(const std::string& what) {
  return Status(StatusCode::kUnavailable, what + ": " + std::strerror(errno));
}

Status WriteAll(int fd, std::string_view bytes, const std::string& path) {
  size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + off, bytes.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == ENOSPC) return ResourceExhausted("write " + path + ": no space left on device");
      return Errno("write " + path);
    }
    off += static_cast<size_t>(n);
  }
  return Status::Ok();
}

Status FsyncDir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Errno("open dir " + dir);
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return Errno("fsync dir " + dir);
  return Status::Ok();
}

// Reads a whole file; NotFound if it does not exist.
StatusOr<std::string> ReadFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return NotFound("blob file " + path + " is gone");
    return Errno("open " + path);
  }
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      Status s = Errno("read " + path);
      ::close(fd);
      return s;
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace

std::string BlobStats::ToString() const {
  return "BlobStats{entries=" + std::to_string(entries) + " bytes=" + std::to_string(bytes) +
         " capacity=" + std::to_string(capacity_bytes) + " hits=" + std::to_string(hits) +
         " misses=" + std::to_string(misses) + " puts=" + std::to_string(puts) +
         " evictions=" + std::to_string(evictions) + " corrupt_drops=" + std::to_string(corrupt_drops) + "}";
}

LocalBlobStore::LocalBlobStore(std::string dir, LocalBlobStoreOptions options, std::unique_ptr<SqliteDb> index)
    : dir_(std::move(dir)), options_(options), index_(std::move(index)) {
  stats_.capacity_bytes = options_.capacity_bytes;
}

LocalBlobStore::~LocalBlobStore() {
  std::lock_guard<std::mutex> lock(mu_);
  Status s = FlushTouchesLocked();
  if (!s.ok()) spdlog::warn("blob store: recency not saved on close: {}", s.ToString());
}

std::string LocalBlobStore::PathOf(const std::string& digest) const {
  return (fs::path(dir_) / "objects" / digest.substr(0, 2) / digest).string();
}

StatusOr<std::unique_ptr<LocalBlobStore>> LocalBlobStore::Open(const std::string& dir, LocalBlobStoreOptions options) {
  if (dir.empty()) return InvalidArgument("dir", "must not be empty");
  if (options.capacity_bytes < 0) return InvalidArgument("capacity_bytes", "must be >= 0 (0 = unlimited)");
  std::error_code ec;
  for (const char* sub : {"objects", "tmp"}) {
    fs::create_directories(fs::path(dir) / sub, ec);
    if (ec) return FailedPrecondition("blob store " + dir + ": cannot create " + sub + ": " + ec.message());
  }
  SqliteOptions sq;
  sq.durable = false;
  StatusOr<std::unique_ptr<SqliteDb>> index = SqliteDb::Open((fs::path(dir) / "index.sqlite").string(), sq);
  if (!index.ok()) return index.status();
  WEFT_RETURN_IF_ERROR((*index)->Migrate(kIndexMigrations, 0));
  std::unique_ptr<LocalBlobStore> store(new LocalBlobStore(dir, options, std::move(*index)));
  std::lock_guard<std::mutex> lock(store->mu_);
  WEFT_RETURN_IF_ERROR(store->ReconcileLocked());
  WEFT_RETURN_IF_ERROR(store->EvictLocked(""));
  spdlog::info("blob store: opened {} ({} blobs, {} bytes, cap {})", dir, store->stats_.entries,
               store->stats_.bytes, options.capacity_bytes);
  return store;
}

Status LocalBlobStore::ReconcileLocked() {
  std::error_code ec;
  // 1. Puts interrupted by a crash.
  for (const auto& e : fs::directory_iterator(fs::path(dir_) / "tmp", ec)) fs::remove(e.path(), ec);
  // 2. Object files on disk; adopt unindexed ones as least recently used.
  Transaction txn(*index_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  WEFT_RETURN_IF_ERROR(index_->Exec("CREATE TEMP TABLE IF NOT EXISTS on_disk (digest TEXT PRIMARY KEY, size INTEGER)"));
  WEFT_RETURN_IF_ERROR(index_->Exec("DELETE FROM on_disk"));
  StatusOr<Stmt> ins = index_->Prepare("INSERT OR REPLACE INTO on_disk(digest, size) VALUES(?, ?)");
  if (!ins.ok()) return ins.status();
  for (const auto& e : fs::recursive_directory_iterator(fs::path(dir_) / "objects", ec)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (!IsSha256Hex(name) || e.path().parent_path().filename() != name.substr(0, 2)) continue;
    ins->Reset();
    ins->BindText(1, name).Bind(2, static_cast<int64_t>(e.file_size(ec)));
    WEFT_RETURN_IF_ERROR(ins->Run());
  }
  if (ec) return Status(StatusCode::kUnavailable, "scan " + dir_ + "/objects: " + ec.message());
  WEFT_RETURN_IF_ERROR(index_->Exec("DELETE FROM blobs WHERE digest NOT IN (SELECT digest FROM on_disk)"));
  WEFT_RETURN_IF_ERROR(index_->Exec(
      "INSERT INTO blobs(digest, size, last_access) SELECT digest, size, 0 FROM on_disk "
      "WHERE digest NOT IN (SELECT digest FROM blobs)"));
  // A file whose size changed behind our back keeps its row; Get will catch the corruption.
  WEFT_RETURN_IF_ERROR(index_->Exec("UPDATE blobs SET size = (SELECT size FROM on_disk o WHERE o.digest = blobs.digest)"));
  WEFT_RETURN_IF_ERROR(index_->Exec("DROP TABLE on_disk"));
  WEFT_RETURN_IF_ERROR(txn.Commit());
  // 3. Totals and the recency clock.
  StatusOr<Stmt> q = index_->Prepare("SELECT COUNT(*), COALESCE(SUM(size), 0), COALESCE(MAX(last_access), 0) FROM blobs");
  if (!q.ok()) return q.status();
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  stats_.entries = q->ColumnInt(0);
  stats_.bytes = q->ColumnInt(1);
  next_access_ = q->ColumnInt(2) + 1;
  return Status::Ok();
}

StatusOr<int64_t> LocalBlobStore::IndexedSizeLocked(const std::string& digest) {
  StatusOr<Stmt> q = index_->Prepare("SELECT size FROM blobs WHERE digest = ?");
  if (!q.ok()) return q.status();
  q->BindText(1, digest);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  if (!*row) return int64_t{-1};
  return q->ColumnInt(0);
}

Status LocalBlobStore::TouchLocked(const std::string& digest) {
  pending_touches_[digest] = next_access_++;
  constexpr size_t kMaxPendingTouches = 1024;
  if (pending_touches_.size() >= kMaxPendingTouches) return FlushTouchesLocked();
  return Status::Ok();
}

Status LocalBlobStore::FlushTouchesLocked() {
  if (pending_touches_.empty()) return Status::Ok();
  Transaction txn(*index_);
  WEFT_RETURN_IF_ERROR(txn.Begin());
  StatusOr<Stmt> u = index_->Prepare("UPDATE blobs SET last_access = MAX(last_access, ?) WHERE digest = ?");
  if (!u.ok()) return u.status();
  for (const auto& [digest, access] : pending_touches_) {
    u->Reset();
    u->Bind(1, access).BindText(2, digest);
    WEFT_RETURN_IF_ERROR(u->Run());
  }
  WEFT_RETURN_IF_ERROR(txn.Commit());
  pending_touches_.clear();
  return Status::Ok();
}

Status LocalBlobStore::DropLocked(const std::string& digest) {
  StatusOr<int64_t> size = IndexedSizeLocked(digest);
  if (!size.ok()) return size.status();
  std::error_code ec;
  fs::remove(PathOf(digest), ec);
  if (ec) return Status(StatusCode::kUnavailable, "remove " + PathOf(digest) + ": " + ec.message());
  pending_touches_.erase(digest);
  if (*size < 0) return Status::Ok();
  StatusOr<Stmt> d = index_->Prepare("DELETE FROM blobs WHERE digest = ?");
  if (!d.ok()) return d.status();
  d->BindText(1, digest);
  WEFT_RETURN_IF_ERROR(d->Run());
  stats_.entries -= 1;
  stats_.bytes -= *size;
  return Status::Ok();
}

Status LocalBlobStore::EvictLocked(const std::string& keep) {
  if (options_.capacity_bytes == 0 || stats_.bytes <= options_.capacity_bytes) return Status::Ok();
  WEFT_RETURN_IF_ERROR(FlushTouchesLocked());  // decide on current recency
  while (stats_.bytes > options_.capacity_bytes) {
    StatusOr<Stmt> q = index_->Prepare(
        "SELECT digest FROM blobs WHERE digest != ? ORDER BY last_access, digest LIMIT 1");
    if (!q.ok()) return q.status();
    q->BindText(1, keep);
    StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;  // only `keep` is left, and it fits by the Put check
    const std::string victim = q->ColumnText(0);
    q = Stmt();
    WEFT_RETURN_IF_ERROR(DropLocked(victim));
    stats_.evictions += 1;
  }
  return Status::Ok();
}

StatusOr<std::string> LocalBlobStore::Put(std::string_view bytes) {
  if (options_.capacity_bytes > 0 && static_cast<int64_t>(bytes.size()) > options_.capacity_bytes) {
    return ResourceExhausted("blob of " + std::to_string(bytes.size()) + " bytes exceeds the cache capacity of " +
                             std::to_string(options_.capacity_bytes) + " bytes");
  }
  const std::string digest = Sha256Hex(bytes);
  const std::string final_path = PathOf(digest);
  std::string temp_path;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.puts += 1;
    StatusOr<int64_t> size = IndexedSizeLocked(digest);
    if (!size.ok()) return size.status();
    std::error_code ec;
    if (*size == static_cast<int64_t>(bytes.size()) && fs::file_size(final_path, ec) == bytes.size() && !ec) {
      WEFT_RETURN_IF_ERROR(TouchLocked(digest));
      return digest;  // already stored: one copy
    }
    temp_path = (fs::path(dir_) / "tmp" / (std::to_string(::getpid()) + "." + std::to_string(next_temp_++))).string();
  }
  // Write and fsync outside the lock (the slow part).
  {
    const int fd = ::open(temp_path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) return Errno("create " + temp_path);
    Status s = WriteAll(fd, bytes, temp_path);
    if (s.ok() && options_.fsync && ::fsync(fd) != 0) s = Errno("fsync " + temp_path);
    if (::close(fd) != 0 && s.ok()) s = Errno("close " + temp_path);
    if (!s.ok()) {
      ::unlink(temp_path.c_str());
      return s;
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  // Rename and index under the lock so that an eviction cannot interleave.
  const std::string shard = fs::path(final_path).parent_path().string();
  std::error_code ec;
  fs::create_directories(shard, ec);
  if (ec) {
    ::unlink(temp_path.c_str());
    return Status(StatusCode::kUnavailable, "create " + shard + ": " + ec.message());
  }
  if (::rename(temp_path.c_str(), final_path.c_str()) != 0) {
    Status s = Errno("rename " + temp_path + " -> " + final_path);
    ::unlink(temp_path.c_str());
    return s;
  }
  if (options_.fsync) WEFT_RETURN_IF_ERROR(FsyncDir(shard));
  StatusOr<int64_t> old_size = IndexedSizeLocked(digest);
  if (!old_size.ok()) return old_size.status();
  StatusOr<Stmt> up = index_->Prepare(
      "INSERT INTO blobs(digest, size, last_access) VALUES(?, ?, ?) "
      "ON CONFLICT(digest) DO UPDATE SET size = excluded.size, last_access = excluded.last_access");
  if (!up.ok()) return up.status();
  up->BindText(1, digest).Bind(2, static_cast<int64_t>(bytes.size())).Bind(3, next_access_++);
  WEFT_RETURN_IF_ERROR(up->Run());
  if (*old_size < 0) {
    stats_.entries += 1;
    stats_.bytes += static_cast<int64_t>(bytes.size());
  } else {
    stats_.bytes += static_cast<int64_t>(bytes.size()) - *old_size;
  }
  WEFT_RETURN_IF_ERROR(EvictLocked(digest));
  return digest;
}

StatusOr<std::string> LocalBlobStore::Get(const std::string& digest) {
  if (!IsSha256Hex(digest)) return InvalidArgument("digest", "must be 64 lowercase hex characters, got '" + digest + "'");
  {
    std::lock_guard<std::mutex> lock(mu_);
    StatusOr<int64_t> size = IndexedSizeLocked(digest);
    if (!size.ok()) return size.status();
    if (*size < 0) {
      stats_.misses += 1;
      return NotFound("blob " + digest + " is not in the cache");
    }
  }
  StatusOr<std::string> bytes = ReadFile(PathOf(digest));
  if (bytes.ok() && Sha256Hex(*bytes) == digest) {
    std::lock_guard<std::mutex> lock(mu_);
    stats_.hits += 1;
    WEFT_RETURN_IF_ERROR(TouchLocked(digest));
    return bytes;
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (!bytes.ok() && bytes.status().code() != StatusCode::kNotFound) return bytes.status();
  // Gone or mismatched. Check again under the lock: a concurrent Put may have just replaced the
  // file with good bytes, which must not be deleted.
  bytes = ReadFile(PathOf(digest));
  if (!bytes.ok()) {
    if (bytes.status().code() != StatusCode::kNotFound) return bytes.status();
    WEFT_RETURN_IF_ERROR(DropLocked(digest));
    stats_.misses += 1;
    return NotFound("blob " + digest + " is not in the cache (its file is gone)");
  }
  if (Sha256Hex(*bytes) == digest) {
    stats_.hits += 1;
    WEFT_RETURN_IF_ERROR(TouchLocked(digest));
    return bytes;
  }
  const size_t got = bytes->size();
  WEFT_RETURN_IF_ERROR(DropLocked(digest));
  stats_.corrupt_drops += 1;
  spdlog::warn("blob store: dropped corrupt blob {} ({} bytes on disk did not match its digest)", digest, got);
  return DataLoss("blob " + digest + " failed its digest check and was dropped; recompute it");
}

StatusOr<bool> LocalBlobStore::Contains(const std::string& digest) {
  if (!IsSha256Hex(digest)) return InvalidArgument("digest", "must be 64 lowercase hex characters");
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<int64_t> size = IndexedSizeLocked(digest);
  if (!size.ok()) return size.status();
  return *size >= 0;
}

Status LocalBlobStore::Remove(const std::string& digest) {
  if (!IsSha256Hex(digest)) return InvalidArgument("digest", "must be 64 lowercase hex characters");
  std::lock_guard<std::mutex> lock(mu_);
  StatusOr<int64_t> size = IndexedSizeLocked(digest);
  if (!size.ok()) return size.status();
  if (*size < 0) return NotFound("blob " + digest + " is not in the cache");
  return DropLocked(digest);
}

BlobStats LocalBlobStore::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace weft::server
