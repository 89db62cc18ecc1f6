#include "server/runner/slice_cache.h"

#include <spdlog/spdlog.h>

#include <map>
#include <optional>

namespace weft::server {

std::string SliceDecision::ToString() const {
  const char* k = kind == kServed ? "served" : kind == kPlanned ? "planned" : "uncached";
  return std::string("SliceDecision{") + k + " hits=" + std::to_string(hits) + " partial=" + std::to_string(partial) +
         " missing=" + std::to_string(missing) + " runs=" + std::to_string(plan.runs_size()) + "}";
}

StatusOr<SliceDecision> PlanFromSlices(const PreparedJob& job, ResultCache& cache) {
  SliceDecision d;
  const SliceableJob* s = job.sliceable();
  if (s == nullptr) return d;
  const std::vector<std::string>& keys = s->slice_keys();
  const std::vector<int32_t>& cells = s->slice_cells();
  const uint64_t target = s->slice_photons();
  if (keys.empty() || cells.empty() || keys.size() * cells.size() > kMaxSlicesPerJob) return d;
  // found[cell index][band]
  std::vector<std::vector<std::optional<CachedSlice>>> found(cells.size(),
                                                             std::vector<std::optional<CachedSlice>>(keys.size()));
  std::map<int32_t, size_t> cell_index;
  for (size_t i = 0; i < cells.size(); ++i) cell_index[cells[i]] = i;
  const int32_t band0 = 0;
  for (size_t b = 0; b < keys.size(); ++b) {
    // Slots stored one per blob (before packs; still served), then the key's packs: per cell, the
    // slice with the most photons (the first one stored among equals).
    auto look = cache.Lookup(keys[b], cells, std::span<const int32_t>(&band0, 1), static_cast<int64_t>(target));
    if (!look.ok()) return look.status();
    for (auto* list : {&look->hits, &look->partial})
      for (ResultEntry& e : *list) {
        auto t = DecodeSliceTally(e.payload);
        if (!t.ok() || static_cast<int64_t>(t->photons) != e.photons) {
          spdlog::warn("slice cache: entry {} of key {} does not decode ({}); recomputing it", e.slot.ToString(),
                       keys[b].substr(0, 12), t.ok() ? "photon count mismatch" : t.status().ToString());
          continue;
        }
        found[cell_index[e.slot.direction]][b] =
            CachedSlice{e.slot.direction, static_cast<int32_t>(b), e.digest, std::move(t).value()};
      }
    auto packs = cache.Packs(keys[b]);
    if (!packs.ok()) return packs.status();
    // Choose first from the indexes, then decode only the chosen slices.
    struct Pick {
      const ResultCache::Pack* pack = nullptr;
      SlicePackEntry entry;
    };
    std::vector<Pick> pick(cells.size());
    for (const ResultCache::Pack& p : *packs) {
      auto index = DecodeSlicePackIndex(p.payload);
      if (!index.ok()) {
        spdlog::warn("slice cache: pack {} of key {} does not decode ({}); not used", p.digest.substr(0, 12),
                     keys[b].substr(0, 12), index.status().ToString());
        continue;
      }
      for (const SlicePackEntry& e : *index) {
        auto at = cell_index.find(e.cell);
        if (at == cell_index.end()) continue;
        const auto& f = found[at->second][b];
        const uint64_t have = pick[at->second].pack ? pick[at->second].entry.photons : f ? f->tally.photons : 0;
        if (e.photons > have) pick[at->second] = Pick{&p, e};
      }
    }
    for (size_t c = 0; c < cells.size(); ++c) {
      if (pick[c].pack == nullptr) continue;
      const Pick& k = pick[c];
      auto t = DecodeSliceTally(k.pack->payload.substr(k.entry.offset, k.entry.size));
      if (!t.ok() || t->photons != k.entry.photons) {
        spdlog::warn("slice cache: cell {} in pack {} of key {} does not decode; recomputing it", cells[c],
                     k.pack->digest.substr(0, 12), keys[b].substr(0, 12));
        continue;
      }
      found[c][b] = CachedSlice{cells[c], static_cast<int32_t>(b), k.pack->digest, std::move(t).value()};
    }
  }
  std::vector<CachedSlice> cached;
  for (size_t c = 0; c < cells.size(); ++c)
    for (size_t b = 0; b < keys.size(); ++b) {
      if (!found[c][b]) {
        ++d.missing;
        continue;
      }
      (found[c][b]->tally.photons >= target ? d.hits : d.partial) += 1;
      auto* pc = d.plan.add_cached();
      pc->set_cell(found[c][b]->cell);
      pc->set_band(found[c][b]->band);
      pc->set_digest(found[c][b]->digest);
      pc->set_photons(found[c][b]->tally.photons);
      cached.push_back(std::move(*found[c][b]));  // photons (read by GroupSliceRuns below) stay
    }
  if (cached.empty()) return d;  // nothing to reuse: the job runs as it is (kUncached)
  // Every slot cached by this very job (same cache key): its result blobs were lost (evicted or
  // corrupt). Recompute it in full, so that the spec gets the same bytes as the first time.
  bool all_own = d.missing == 0 && d.partial == 0;
  for (const CachedSlice& c : cached) all_own = all_own && c.tally.origin == job.cache_key();
  if (all_own) return d;
  const std::vector<SliceRun> runs =
      GroupSliceRuns(cells, static_cast<int32_t>(keys.size()), target, [&](size_t c, int32_t b) -> uint64_t {
        const auto& f = found[c][static_cast<size_t>(b)];
        return f ? f->tally.photons : 0;
      });
  for (const SliceRun& r : runs) {
    auto* pr = d.plan.add_runs();
    for (int32_t c : r.cells) pr->add_cells(c);
    for (int32_t b : r.bands) pr->add_bands(b);
    pr->set_photons(r.photons);
    pr->set_stream(r.stream);
  }
  auto planned = s->WithSlicePlan(d.plan, std::move(cached));
  if (!planned.ok()) return planned.status();
  d.job = std::move(planned).value();
  d.kind = runs.empty() ? SliceDecision::kServed : SliceDecision::kPlanned;
  return d;
}

StatusOr<std::shared_ptr<const PreparedJob>> RestoreSlicePlan(const PreparedJob& job,
                                                              const weft::v1::SlicePlan& plan, ResultCache& cache) {
  const SliceableJob* s = job.sliceable();
  if (s == nullptr)
    return FailedPrecondition("the job was planned from the slice cache but this server cannot slice it; resubmit");
  std::vector<CachedSlice> cached;
  std::map<std::string, std::string> blobs;  // digest -> verified bytes (a pack serves many slots)
  for (const auto& c : plan.cached()) {
    const std::string where = ResultSlot{c.cell(), c.band()}.ToString();
    auto at = blobs.find(c.digest());
    if (at == blobs.end()) {
      auto bytes = cache.Payload(c.digest());
      if (!bytes.ok())
        return DataLoss("cached slice " + where + " that the job was planned with is no longer stored intact (" +
                        bytes.status().ToString() + "); resubmit the job");
      at = blobs.emplace(c.digest(), std::move(bytes).value()).first;
    }
    auto t = IsSlicePack(at->second) ? SliceFromPack(at->second, c.cell()) : DecodeSliceTally(at->second);
    if (!t.ok()) return DataLoss("cached slice " + where + ": " + t.status().message() + "; resubmit the job");
    if (t->photons != c.photons()) return DataLoss("cached slice " + where + ": photon count changed; resubmit");
    cached.push_back(CachedSlice{c.cell(), c.band(), c.digest(), std::move(t).value()});
  }
  return s->WithSlicePlan(plan, std::move(cached));
}

Status StoreSlices(ResultCache& cache, const std::vector<CacheSlice>& slices) {
  // One pack per slice key (band) holding all of its cells.
  std::map<std::string, std::vector<SlicePackItem>> by_key;
  for (const CacheSlice& s : slices)
    by_key[s.key].push_back(SlicePackItem{s.cell, static_cast<uint64_t>(s.photons), s.payload});
  Status first = Status::Ok();
  for (auto& [key, items] : by_key) {
    auto pack = EncodeSlicePack(std::move(items));
    Status st = pack.ok() ? cache.StorePack(key, *pack) : pack.status();
    if (!st.ok() && first.ok()) first = st;
  }
  return first;
}

}  // namespace weft::server
