#include "server/cache/result_cache.h"

#include <filesystem>
#include <map>
#include <set>

#include <spdlog/spdlog.h>

#include "server/cache/sha256.h"

namespace weft::server {
namespace {

constexpr Migration kMigrations[] = {
    {1, "result entries per (cache key, direction, band)",
     "CREATE TABLE entries (cache_key TEXT NOT NULL, direction INTEGER NOT NULL, band INTEGER NOT NULL,"
     " photons INTEGER NOT NULL, digest TEXT NOT NULL, PRIMARY KEY (cache_key, direction, band));"},
    {2, "packs: blobs of many slots of one key",
     "CREATE TABLE packs (cache_key TEXT NOT NULL, digest TEXT NOT NULL, PRIMARY KEY (cache_key, digest));"},
};

Status ValidateIndices(std::span<const int32_t> v, const char* field) {
  if (v.empty()) return InvalidArgument(field, "must list at least one index");
  std::set<int32_t> seen;
  for (int32_t i : v) {
    if (i < 0) return InvalidArgument(field, "index " + std::to_string(i) + " is negative");
    if (!seen.insert(i).second) return InvalidArgument(field, "index " + std::to_string(i) + " is listed twice");
  }
  return Status::Ok();
}

}  // namespace

std::string ResultSlot::ToString() const {
  return "(dir " + std::to_string(direction) + ", band " + std::to_string(band) + ")";
}

std::string CacheLookup::ToString() const {
  std::string s = "CacheLookup{hits=[";
  for (const auto& e : hits) s += e.slot.ToString() + "@" + std::to_string(e.photons) + " ";
  s += "] partial=[";
  for (const auto& e : partial) s += e.slot.ToString() + "@" + std::to_string(e.photons) + " ";
  s += "] missing=[";
  for (const auto& m : missing) s += m.ToString() + " ";
  return s + "]}";
}

std::string ResultCacheStats::ToString() const {
  return "ResultCacheStats{entries=" + std::to_string(entries) + " slot_hits=" + std::to_string(slot_hits) +
         " slot_partial=" + std::to_string(slot_partial) + " slot_misses=" + std::to_string(slot_misses) +
         " packs=" + std::to_string(packs) + " stores=" + std::to_string(stores) + " dropped=" + std::to_string(dropped) + "}";
}

ResultCache::ResultCache(std::unique_ptr<SqliteDb> index, BlobStore* blobs) : index_(std::move(index)), blobs_(blobs) {}
ResultCache::~ResultCache() = default;

StatusOr<std::unique_ptr<ResultCache>> ResultCache::Open(const std::string& dir, BlobStore* blobs) {
  if (blobs == nullptr) return InvalidArgument("blobs", "must not be null");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return FailedPrecondition("result cache " + dir + ": cannot create: " + ec.message());
  SqliteOptions sq;
  sq.durable = false;
  StatusOr<std::unique_ptr<SqliteDb>> index =
      SqliteDb::Open((std::filesystem::path(dir) / "results.sqlite").string(), sq);
  if (!index.ok()) return index.status();
  WEFT_RETURN_IF_ERROR((*index)->Migrate(kMigrations, 0));
  std::unique_ptr<ResultCache> cache(new ResultCache(std::move(*index), blobs));
  StatusOr<Stmt> q = cache->index_->Prepare("SELECT COUNT(*) FROM entries");
  if (!q.ok()) return q.status();
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  cache->stats_.entries = q->ColumnInt(0);
  q = cache->index_->Prepare("SELECT COUNT(*) FROM packs");
  if (!q.ok()) return q.status();
  row = q->Step();
  if (!row.ok()) return row.status();
  cache->stats_.packs = q->ColumnInt(0);
  return cache;
}

StatusOr<CacheLookup> ResultCache::Lookup(const std::string& cache_key, std::span<const int32_t> directions,
                                          std::span<const int32_t> bands, int64_t min_photons) {
  if (!IsSha256Hex(cache_key)) return InvalidArgument("cache_key", "must be 64 lowercase hex characters");
  WEFT_RETURN_IF_ERROR(ValidateIndices(directions, "directions"));
  WEFT_RETURN_IF_ERROR(ValidateIndices(bands, "bands"));
  if (min_photons < 0) return InvalidArgument("min_photons", "must be >= 0");

  // 1. What the index holds for this key (one query; the request is filtered in memory).
  struct Row {
    int64_t photons;
    std::string digest;
  };
  std::map<ResultSlot, Row> indexed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    StatusOr<Stmt> q = index_->Prepare("SELECT direction, band, photons, digest FROM entries WHERE cache_key = ?");
    if (!q.ok()) return q.status();
    q->BindText(1, cache_key);
    for (;;) {
      StatusOr<bool> row = q->Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      indexed[ResultSlot{static_cast<int32_t>(q->ColumnInt(0)), static_cast<int32_t>(q->ColumnInt(1))}] =
          Row{q->ColumnInt(2), q->ColumnText(3)};
    }
  }
  // 2. Fetch and verify the payloads of the requested slots (outside our lock; the blob store is
  //    thread-safe). An evicted or corrupt blob makes its slot missing.
  CacheLookup out;
  std::vector<ResultSlot> stale;
  for (int32_t d : directions) {
    for (int32_t b : bands) {
      const ResultSlot slot{d, b};
      auto it = indexed.find(slot);
      if (it == indexed.end()) {
        out.missing.push_back(slot);
        continue;
      }
      StatusOr<std::string> payload = blobs_->Get(it->second.digest);
      if (!payload.ok()) {
        const StatusCode c = payload.status().code();
        if (c != StatusCode::kNotFound && c != StatusCode::kDataLoss) return payload.status();
        stale.push_back(slot);
        out.missing.push_back(slot);
        continue;
      }
      ResultEntry e{slot, it->second.photons, it->second.digest, std::move(*payload)};
      (e.photons >= min_photons ? out.hits : out.partial).push_back(std::move(e));
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  for (const ResultSlot& s : stale) {
    // Remove the row only if it still names the blob that failed (a concurrent Store may have
    // replaced it with a good one).
    StatusOr<Stmt> d = index_->Prepare(
        "DELETE FROM entries WHERE cache_key = ? AND direction = ? AND band = ? AND digest = ?");
    if (!d.ok()) return d.status();
    d->BindText(1, cache_key).Bind(2, s.direction).Bind(3, s.band).BindText(4, indexed[s].digest);
    WEFT_RETURN_IF_ERROR(d->Run());
    if (index_->Changes() > 0) {
      stats_.entries -= 1;
      stats_.dropped += 1;
    }
  }
  stats_.slot_hits += static_cast<int64_t>(out.hits.size());
  stats_.slot_partial += static_cast<int64_t>(out.partial.size());
  stats_.slot_misses += static_cast<int64_t>(out.missing.size());
  return out;
}

Status ResultCache::Store(const std::string& cache_key, ResultSlot slot, int64_t photons, std::string_view payload) {
  if (!IsSha256Hex(cache_key)) return InvalidArgument("cache_key", "must be 64 lowercase hex characters");
  if (slot.direction < 0) return InvalidArgument("slot.direction", "must be >= 0");
  if (slot.band < 0) return InvalidArgument("slot.band", "must be >= 0");
  if (photons <= 0) return InvalidArgument("photons", "must be > 0");
  StatusOr<std::string> digest = blobs_->Put(payload);
  if (!digest.ok()) return digest.status();
  std::lock_guard<std::mutex> lock(mu_);
  stats_.stores += 1;
  StatusOr<Stmt> q = index_->Prepare(
      "SELECT photons FROM entries WHERE cache_key = ? AND direction = ? AND band = ?");
  if (!q.ok()) return q.status();
  q->BindText(1, cache_key).Bind(2, slot.direction).Bind(3, slot.band);
  StatusOr<bool> row = q->Step();
  if (!row.ok()) return row.status();
  const bool exists = *row;
  if (exists && q->ColumnInt(0) > photons) return Status::Ok();  // keep the more accurate entry
  q = Stmt();
  StatusOr<Stmt> up = index_->Prepare(
      "INSERT INTO entries(cache_key, direction, band, photons, digest) VALUES(?,?,?,?,?) "
      "ON CONFLICT(cache_key, direction, band) DO UPDATE SET photons = excluded.photons, digest = excluded.digest");
  if (!up.ok()) return up.status();
  up->BindText(1, cache_key).Bind(2, slot.direction).Bind(3, slot.band).Bind(4, photons).BindText(5, *digest);
  WEFT_RETURN_IF_ERROR(up->Run());
  if (!exists) stats_.entries += 1;
  return Status::Ok();
}

StatusOr<std::string> ResultCache::Payload(const std::string& digest) const {
  if (!IsSha256Hex(digest)) return InvalidArgument("digest", "must be 64 lowercase hex characters");
  return blobs_->Get(digest);
}

Status ResultCache::StorePack(const std::string& cache_key, std::string_view payload) {
  if (!IsSha256Hex(cache_key)) return InvalidArgument("cache_key", "must be 64 lowercase hex characters");
  StatusOr<std::string> digest = blobs_->Put(payload);
  if (!digest.ok()) return digest.status();
  std::lock_guard<std::mutex> lock(mu_);
  stats_.stores += 1;
  StatusOr<Stmt> up = index_->Prepare("INSERT OR IGNORE INTO packs(cache_key, digest) VALUES(?,?)");
  if (!up.ok()) return up.status();
  up->BindText(1, cache_key).BindText(2, *digest);
  WEFT_RETURN_IF_ERROR(up->Run());
  if (index_->Changes() > 0) stats_.packs += 1;
  return Status::Ok();
}

StatusOr<std::vector<ResultCache::Pack>> ResultCache::Packs(const std::string& cache_key) {
  if (!IsSha256Hex(cache_key)) return InvalidArgument("cache_key", "must be 64 lowercase hex characters");
  std::vector<std::string> digests;
  {
    std::lock_guard<std::mutex> lock(mu_);
    StatusOr<Stmt> q = index_->Prepare("SELECT digest FROM packs WHERE cache_key = ? ORDER BY rowid");
    if (!q.ok()) return q.status();
    q->BindText(1, cache_key);
    for (;;) {
      StatusOr<bool> row = q->Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      digests.push_back(q->ColumnText(0));
    }
  }
  std::vector<Pack> out;
  std::vector<std::string> stale;
  for (std::string& d : digests) {  // outside our lock: the blob store is thread-safe
    StatusOr<std::string> payload = blobs_->Get(d);
    if (!payload.ok()) {
      const StatusCode c = payload.status().code();
      if (c != StatusCode::kNotFound && c != StatusCode::kDataLoss) return payload.status();
      stale.push_back(d);
      continue;
    }
    out.push_back(Pack{std::move(d), std::move(*payload)});
  }
  std::lock_guard<std::mutex> lock(mu_);
  for (const std::string& d : stale) {
    StatusOr<Stmt> del = index_->Prepare("DELETE FROM packs WHERE cache_key = ? AND digest = ?");
    if (!del.ok()) return del.status();
    del->BindText(1, cache_key).BindText(2, d);
    WEFT_RETURN_IF_ERROR(del->Run());
    if (index_->Changes() > 0) {
      stats_.packs -= 1;
      stats_.dropped += 1;
    }
  }
  return out;
}

ResultCacheStats ResultCache::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace weft::server
